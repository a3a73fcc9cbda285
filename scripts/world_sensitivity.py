"""Which assumptions the results lean on: one world factor at a time at each end of its range, the
others as the default ensemble, on the same throws of the tuning objects A–C, both controllers.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/world_sensitivity.py --out out/sensitivity \\
        [--throws 10] [--seed 2812] [--workers 2] [--controllers catch,paper] [--rows a,b]

Each row is a campaign per object (A, B, C; ``--throws`` each; GMM, centre, oracle perception)
and controller with one episode setting changed; the ``default`` row is the world as shipped.
Printed per row and controller: caught / throws with the Wilson 95 % interval, the change against
the default in points, McNemar's exact p on the paired throws (same objects and seeds), and the
failure-reason mix. Resumable (each campaign folder resumes); the table goes to stdout
(``--json``: the rows as one JSON object).

The ends come from the sources of docs/world.md and docs/robot.md: the contact ranges'
(``DEFAULT_RANGES``) ends pinned for every throw (the draw order kept, so the throws stay paired);
the two other throw styles; backspin 0 and 1 rev/s around the default 0.5; the box's long edge
across the pinch (``long_axis = "y"``) instead of along x; the mean flight time at the ends of
the default U(0.40, 0.50) s; the armature of the rotor inertia times the gear ratio squared
(mjlab: 0.004026 / 0.004026 / 0.009059 kg m², the menagerie's 0.01 being the default); the URDF's
zero joint damping (the menagerie's 1 / 2 / 2 N m s/rad being the default); an actuator delay of
0 and 5 ms around the modelled 2 ms.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from quadcatch.conventions import TRAINING_OBJECTS
from quadcatch.experiments.backends import BackendConfig
from quadcatch.experiments.campaign import CampaignConfig, campaign_executor, run_campaign
from quadcatch.sim.contact import DEFAULT_RANGES as R

sys.path.insert(0, str(Path(__file__).resolve().parent))
from paired_campaigns import paired
from paired_campaigns import summarize as summarize_results


def _pin(**ends: str) -> dict[str, Any]:
    """contact_ranges pinning each named range at its ``lo`` or ``hi`` end."""
    return {k: [getattr(R, k)[0 if e == "lo" else 1]] * 2 for k, e in ends.items()}


_FRICTION = ("foot_friction", "link_friction", "floor_friction")
#: (row name, what it changes, the episode settings)
ROWS: list[tuple[str, str, dict[str, Any]]] = [
    ("default", "the shipped world", {}),
    ("restitution-lo", f"e = {R.restitution[0]}", {"contact_ranges": _pin(restitution="lo")}),
    ("restitution-hi", f"e = {R.restitution[1]}", {"contact_ranges": _pin(restitution="hi")}),
    ("friction-lo", "μ foot 0.5, link/floor 0.25",
     {"contact_ranges": _pin(**dict.fromkeys(_FRICTION, "lo"))}),
    ("friction-hi", "μ foot 0.9, link/floor 0.65",
     {"contact_ranges": _pin(**dict.fromkeys(_FRICTION, "hi"))}),
    ("stiffness-lo", f"K = {R.stiffness_n_m[0]:.0e} N/m",
     {"contact_ranges": _pin(stiffness_n_m="lo")}),
    ("stiffness-hi", f"K = {R.stiffness_n_m[1]:.0e} N/m",
     {"contact_ranges": _pin(stiffness_n_m="hi")}),
    ("style-casual", "throw style casual", {"throw_style": "casual"}),
    ("style-tumbling", "throw style tumbling", {"throw_style": "tumbling"}),
    ("backspin-0", "backspin 0 rev/s", {"backspin_rev_s": 0.0}),
    ("backspin-1", "backspin 1 rev/s", {"backspin_rev_s": 1.0}),
    ("long-axis-across", "long edge along y (across the pinch)", {"long_axis": "y"}),
    ("flight-0.40", "flight time U(0.35, 0.45) s", {"flight_time_s": 0.40}),
    ("flight-0.50", "flight time U(0.45, 0.55) s", {"flight_time_s": 0.50}),
    ("armature-lo", "armature 0.004 / 0.004 / 0.009 kg m² (mjlab)",
     {"joint_armature_kgm2": [0.004026, 0.004026, 0.009059]}),
    ("damping-0", "joint damping 0 (URDF)", {"joint_damping_nms_rad": [0.0, 0.0, 0.0]}),
    ("delay-0", "actuator delay 0 ms", {"actuator_delay_s": 0.0}),
    ("delay-5", "actuator delay 5 ms", {"actuator_delay_s": 0.005}),
]  # fmt: skip


def run_row(
    name: str, episode: dict[str, Any], controller: str, args: argparse.Namespace, executor: Any
) -> dict[tuple[str, int], dict[str, Any]]:
    """Every throw of one row and controller, keyed by (object, seed)."""
    out: dict[tuple[str, int], dict[str, Any]] = {}
    for obj in TRAINING_OBJECTS:
        cfg = CampaignConfig(
            methods=("gmm",), aim="center", throws=args.throws, seed=args.seed, object_name=obj,
            perception="oracle", episode={**args.episode, **episode, "controller": controller},
        )  # fmt: skip
        folder = args.out / controller / name / obj
        res = run_campaign(cfg, folder, executor=executor, progress=False)
        out.update({(obj, int(rec["seed"])): rec["result"] for rec in res.records})
    return out


def summarize(
    rows: dict[str, dict[tuple[str, int], dict[str, Any]]], base: str = "default"
) -> dict[str, Any]:
    ref = rows[base]
    out = {}
    for name, res in rows.items():
        keys = sorted(set(res) & set(ref))
        s = summarize_results([res[x] for x in keys])
        p = paired(res, ref, keys)  # a: this row, b: the default
        gained, lost = p["a_only"], p["b_only"]
        out[name] = {
            **{k: s[k] for k in ("caught", "throws", "success_rate", "ci95")},
            "delta_points": 100.0 * (gained - lost) / s["throws"], "gained": gained, "lost": lost,
            "mcnemar_p": p["mcnemar_p"], "reasons": s["reasons"],
        }  # fmt: skip
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="folder of the campaigns")
    ap.add_argument("--throws", type=int, default=10, help="throws per object (default 10)")
    ap.add_argument("--seed", type=int, default=2812, help="campaign seed (default 2812)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--controllers", default="catch,paper")
    ap.add_argument("--rows", default=",".join(r[0] for r in ROWS), help="a subset of the rows")
    ap.add_argument(
        "--episode", type=json.loads, default={}, metavar="JSON",
        help="EpisodeConfig settings under every row, e.g. '{\"friction_response\": \"normal\"}' "
        "(the world the table was measured in before 2026-12-24)",
    )  # fmt: skip
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    wanted = [r.strip() for r in args.rows.split(",") if r.strip()]
    table = {r[0]: r for r in ROWS}
    unknown = [r for r in wanted if r not in table]
    if unknown:
        ap.error(f"unknown row(s) {unknown}; choose from {', '.join(table)}")
    if "default" not in wanted:
        wanted.insert(0, "default")
    executor = campaign_executor(BackendConfig(workers=args.workers))
    report: dict[str, Any] = {"seed": args.seed, "throws_per_object": args.throws, "rows": {}}
    try:
        for ctl in (c.strip() for c in args.controllers.split(",") if c.strip()):
            rows = {n: run_row(n, table[n][2], ctl, args, executor) for n in wanted}
            report["rows"][ctl] = summarize(rows)
    finally:
        if executor is not None:
            executor.shutdown()
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"A, B, C × {args.throws} throws, centre, GMM, oracle, campaign seed {args.seed}; "
          "paired against the default row\n")  # fmt: skip
    for ctl, rows in report["rows"].items():
        print(f"controller `{ctl}`\n")
        print("| row | changes | caught [Wilson 95 %] | Δ points | +/− | McNemar p | failures |")
        print("|---|---|---|---|---|---|---|")
        for name, s in rows.items():
            mix = ", ".join(f"{k} {v}" for k, v in s["reasons"].items()) or "—"
            lo, hi = s["ci95"]
            print(
                f"| {name} | {table[name][1]} | {s['caught']}/{s['throws']} = "
                f"{100 * s['success_rate']:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] "
                f"| {s['delta_points']:+.0f} | +{s['gained']}/−{s['lost']} "
                f"| {s['mcnemar_p']:.2g} | {mix} |"
            )
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
