"""The contact bench's table: every object A–D at both ends of every contact range, expected
(the spring–damper the sourced parameters imply) against measured (MuJoCo), at one or more
physics steps.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_contact.py [--dt-ms 0.2 0.25 0.5] [--json]
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_contact.py --dt-ms 0.125 0.2 0.25 \
        --scan-restitution 0.03 0.05 0.07 0.1 0.13 0.15
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_contact.py --slide [--time-scale 1 3 10] \
        [--json]

Impacts (:mod:`quadcatch.sim.contact_bench`): a box dropped from 0.3 m onto a fixed foot, and a
50 kg foot striking the free box at 4.5 m/s, at each (stiffness, restitution) corner — contact
time, restitution, deepest penetration and peak force, measured and expected, and the worst
ratio. Pinches: the controller's squeeze force (``squeeze`` preset across the box's width) at
each (friction, stiffness, patch radius) corner — penetration against MuJoCo's static
relation (1 − d) F / K and the physical F / K, slip under gravity and under a ±2 g shake; and the
same pinch 1 cm off the box's centre, where torsional friction alone resists gravity's twist
(informative: reported, not required to hold). The last line says whether every impact is within
20 % and every centred pinch held.

``--slide``: instead, the box launched at 4 m/s between two feet pressing 100 N each
(:func:`~quadcatch.sim.contact_bench.slide`), at both stiffness ends and restitutions 0.07 /
0.3 / 0.6, with each friction response (:data:`~quadcatch.sim.contact.FRICTION_RESPONSES`):
its deceleration over 2 ms against Coulomb's 2 μ N / m with the normal force MuJoCo realised.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from quadcatch.conventions import OBJECTS
from quadcatch.sim import contact_bench as bench
from quadcatch.sim.contact import (
    DEFAULT_RANGES,
    FRICTION_RESPONSES,
    ContactMaterial,
    smallest_restitution,
)

CORNERS = [("lo", "lo"), ("lo", "hi"), ("hi", "lo"), ("hi", "hi")]


def run(dt_s: float) -> dict[str, object]:
    impacts, pinches = [], []
    for name in OBJECTS:
        for k, e in CORNERS:
            mat = DEFAULT_RANGES.corner(k, e, "lo", "lo").foot
            for fn in (bench.drop, bench.strike):
                m = fn(name, mat, dt_s)
                impacts.append({"stiffness": k, "restitution_end": e, **m.to_dict()})
        force = bench.squeeze_force_n(name)
        for mu in ("lo", "hi"):
            for k in ("lo", "hi"):
                for a in ("lo", "hi"):
                    mat = DEFAULT_RANGES.corner(k, "lo", mu, a).foot
                    p = bench.pinch(name, mat, dt_s, force)
                    off = bench.pinch(name, mat, dt_s, force, offset_m=0.01)
                    pinches.append(
                        {"friction": mu, "stiffness": k, "patch": a, **p.to_dict(),
                         "offcentre_held": off.held,
                         "offcentre_rotation_deg": off.rotation_shake_deg}
                    )  # fmt: skip
    worst = max(
        abs(r - 1.0)
        for m in impacts
        for q, r in m["ratios"].items()  # type: ignore[attr-defined]
        if q != "restitution"
    )
    worst_e = max(abs(float(m["restitution_error"])) for m in impacts)  # type: ignore[arg-type]
    ok = all(m["agrees"] for m in impacts) and all(p["held"] for p in pinches)
    return {"dt_s": dt_s, "impacts": impacts, "pinches": pinches, "worst_ratio_error": worst,
            "worst_restitution_error": worst_e, "pass": ok}  # fmt: skip


def scan_restitution(dt_s: float, values: list[float]) -> list[dict[str, object]]:
    """The stiff end of the stiffness range at each restitution in ``values``: drop and strike of
    every object, the worst ratio error and whether every impact agrees (the smallest e the step
    resolves within the bench's tolerances)."""
    rows = []
    k = DEFAULT_RANGES.stiffness_n_m[1]
    for e in values:
        worst, worst_e, fails = 0.0, 0.0, []
        for name in OBJECTS:
            mat = ContactMaterial(k, e, DEFAULT_RANGES.foot_friction[0],
                                  DEFAULT_RANGES.patch_radius_m[0])  # fmt: skip
            for fn in (bench.drop, bench.strike):
                m = fn(name, mat, dt_s)
                worst = max(worst, m.worst_ratio_error())
                worst_e = max(worst_e, abs(m.restitution_error()))
                if not m.agrees():
                    fails.append(f"{name} {m.experiment}")
        rows.append({"dt_s": dt_s, "restitution": e, "worst_ratio_error": worst,
                     "worst_restitution_error": worst_e, "fails": fails,
                     "smallest_e_two_step": smallest_restitution(k, 0.15, dt_s)})  # fmt: skip
    return rows


def _print(res: dict[str, object]) -> None:
    dt = float(res["dt_s"])  # type: ignore[arg-type]
    print(f"\n## physics step {dt * 1e3:g} ms\n")
    print("| object | test | K | e | contact time ms (exp) | restitution (exp) | "
          "penetration mm (exp) | peak force N (exp) | worst ratio | e error |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for m in res["impacts"]:  # type: ignore[attr-defined]
        worst = max(
            (r for q, r in m["ratios"].items() if q != "restitution"), key=lambda r: abs(r - 1.0)
        )
        print(
            f"| {m['object_name']} | {m['experiment']} | {m['stiffness']} | {m['restitution_end']} "
            f"| {m['contact_time_s'] * 1e3:.2f} ({m['expected_contact_time_s'] * 1e3:.2f}) "
            f"| {m['restitution']:.3f} ({m['expected_restitution']:.3f}) "
            f"| {m['max_penetration_m'] * 1e3:.2f} ({m['expected_max_penetration_m'] * 1e3:.2f}) "
            f"| {m['peak_force_n']:.0f} ({m['expected_peak_force_n']:.0f}) | {worst:.3f} "
            f"| {m['restitution_error']:+.3f}" + (" TUNNELLED" if m["tunnelled"] else "") + " |"
        )
    print("\n| object | μ | K | patch | squeeze N | penetration mm (MuJoCo static exp; "
          "physical F/K) | slip under g / 2 g shake mm | held | 1 cm off-centre: held, "
          "twist ° |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for p in res["pinches"]:  # type: ignore[attr-defined]
        print(
            f"| {p['object_name']} | {p['friction']} | {p['stiffness']} | {p['patch']} "
            f"| {p['force_n']:.0f} "
            f"| {p['penetration_m'] * 1e3:.3f} ({p['expected_penetration_mujoco_m'] * 1e3:.3f}; "
            f"{p['expected_penetration_physical_m'] * 1e3:.2f}) "
            f"| {p['slip_gravity_m'] * 1e3:.3f} / {p['slip_shake_m'] * 1e3:.3f} | {p['held']} "
            f"| {p['offcentre_held']}, {p['offcentre_rotation_deg']:.1f} |"
        )
    print(f"\nworst |measured/expected − 1| over the impacts (time, penetration, force): "
          f"{res['worst_ratio_error']:.3f}; worst |restitution error|: "
          f"{res['worst_restitution_error']:.3f}; every impact within 20 % and ±0.03 and every "
          f"centred pinch held: {res['pass']}")  # fmt: skip
    twist = max(float(p["offcentre_rotation_deg"]) for p in res["pinches"])  # type: ignore[attr-defined]
    held = all(p["offcentre_held"] for p in res["pinches"])  # type: ignore[attr-defined]
    print(f"1 cm off-centre pinches under the ±2 g shake: all held {held}, largest twist "
          f"{twist:.3f}° (the no-slip pass keeps it; docs/architecture.md)")  # fmt: skip


def _slide(dt_s: float, as_json: bool, scales: list[float]) -> None:
    rows = []
    for k in DEFAULT_RANGES.stiffness_n_m:
        for e in (0.07, 0.3, 0.6):
            mat = ContactMaterial(k, e, 0.7, 0.005)
            for resp in FRICTION_RESPONSES:
                for scale in scales if resp == "mindlin" else [1.0]:
                    r = bench.slide("B", mat, dt_s, 100.0, friction_response=resp,
                                    friction_time_scale=scale)  # fmt: skip
                    name = resp if scale == 1.0 else f"{resp} ×{scale:g}"
                    rows.append({"stiffness_n_m": k, "restitution": e, **r.to_dict(),
                                 "friction_response": name})  # fmt: skip
    if as_json:
        print(json.dumps(rows))
        return
    print("| K N/m | e | friction response | deceleration m/s² | 2 μ F / m | realised normal N "
          "| decel / (2 μ N / m) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['stiffness_n_m']:.0e} | {r['restitution']:g} | {r['friction_response']} "
              f"| {r['decel_m_s2']:.0f} | {r['coulomb_m_s2']:.0f} | {r['normal_n']:.0f} "
              f"| {r['ratio_actual']:.2f} |")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dt-ms", type=float, nargs="+", default=[0.2])
    ap.add_argument("--json", action="store_true")
    ap.add_argument(
        "--scan-restitution", type=float, nargs="+", metavar="E",
        help="instead of the table: the stiff end at these restitutions, every object, per step",
    )  # fmt: skip
    ap.add_argument(
        "--slide", action="store_true",
        help="instead of the table: sliding friction against Coulomb, per friction response",
    )  # fmt: skip
    ap.add_argument(
        "--time-scale", type=float, nargs="+", default=[1.0], metavar="S",
        help="with --slide: the mindlin rows' friction time constant × each S",
    )  # fmt: skip
    ap.add_argument(
        "--noslip", type=int, default=None, metavar="N",
        help="the rigs' no-slip iterations instead of the episodes' (a solver comparison)",
    )  # fmt: skip
    ap.add_argument(
        "--impratio", type=float, default=None, metavar="R",
        help="the rigs' friction-to-normal impedance ratio instead of the episodes' 10",
    )  # fmt: skip
    ap.add_argument(
        "--primal", action="store_true",
        help="the no-slip remedy inside MuJoCo's Newton solver (primalnoslip; --noslip N passes)",
    )  # fmt: skip
    args = ap.parse_args()
    changes: dict[str, Any] = {
        k: v for k, v in (("noslip_iterations", args.noslip), ("impratio", args.impratio))
        if v is not None
    }  # fmt: skip
    if args.primal:
        changes["noslip_primal"] = True
    with bench.solver(**changes) as cfg:
        if changes:
            kind = " (primal passes)" if cfg.noslip_primal else ""
            print(f"solver: noslip_iterations {cfg.noslip_iterations}{kind}, "
                  f"impratio {cfg.impratio:g}")  # fmt: skip
        _main(args)


def _main(args: argparse.Namespace) -> None:
    if args.slide:
        _slide(args.dt_ms[0] * 1e-3, args.json, args.time_scale)
        return
    if args.scan_restitution:
        rows = [r for dt in args.dt_ms for r in scan_restitution(dt * 1e-3, args.scan_restitution)]
        if args.json:
            print(json.dumps(rows))
            return
        print("| step ms | e | worst ratio error | worst e error | failing | two-step e_min (D) |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {float(r['dt_s']) * 1e3:g} | {r['restitution']:g} "  # type: ignore[arg-type]
                  f"| {r['worst_ratio_error']:.3f} | {r['worst_restitution_error']:.3f} "
                  f"| {', '.join(r['fails']) or '—'} | {r['smallest_e_two_step']:.4f} |")  # type: ignore[arg-type]  # fmt: skip
        return
    results = [run(dt * 1e-3) for dt in args.dt_ms]
    if args.json:
        print(json.dumps(results))
        return
    for r in results:
        _print(r)
    m_f = bench.foot_effective_mass_kg()
    print(
        f"\na front foot's lateral effective mass in the kneel: {m_f:.3f} kg — a box of m kg "
        "meets a realised stiffness K · m_f / (m_f + m): "
        + ", ".join(f"{n} {m_f / (m_f + o.mass_kg):.2f} K" for n, o in OBJECTS.items())
    )


if __name__ == "__main__":
    main()
