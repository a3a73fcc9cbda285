"""The catch issue's figures from ``scripts/evaluate_catch.sh OUT``, as markdown: each figure with
its target, its rate with the Wilson 95 % interval, the failure mix, whether the target is met
(point estimate ≥ p and Wilson lower bound ≥ p − 5 points), the paired comparisons (delays and
arrival offsets against the same throws unshifted, McNemar's exact p), the workspace-conditional
limits, the power over catches and Table I for both controllers.

    .venv/bin/python scripts/evaluate_catch_report.py OUT [--json]
    .venv/bin/python scripts/evaluate_catch_report.py OUT --before OUT_BEFORE   # a re-baseline

A figure whose campaign has not run (or not finished) is reported as missing, not left out.
``--before`` compares every figure's campaign with the same one in ``OUT_BEFORE`` (the same
script and seed on the tree before a change that alters bits): per figure both rates, the throws
caught by one only, McNemar's exact p, the paired difference with its 95 % interval (whether it
lies within ±5 points) and both failure mixes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.errors import InputError
from quadcatch.experiments.campaign import RESULTS_NAME
from quadcatch.experiments.stats import wilson_interval
from quadcatch.robot.workspace import CatchFrame, Workspace

sys.path.insert(0, str(Path(__file__).resolve().parent))
from paired_campaigns import load, paired, summarize

METHODS = ("plane", "min-distance", "gmm")
#: the paper's Table I (real Go1, 50 centre throws of D per method): successes of 50
PAPER_TABLE_I = {"plane": 35, "min-distance": 39, "gmm": 40}


def _results(out: Path, name: str, method: str = "gmm") -> dict[int, dict[str, Any]]:
    folder = out / name
    if not (folder / RESULTS_NAME).is_file():
        return {}
    try:
        return load(folder, method)
    except InputError:
        return {}


def _rate(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} = {100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]"


def _mix(results: list[dict[str, Any]]) -> str:
    return (
        ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in summarize(results)["reasons"].items())
        or "none"
    )


def _meets(k: int, n: int, target: float) -> bool:
    lo, _ = wilson_interval(k, n)
    return k / n >= target and lo >= target - 0.05


def _row(
    figure: str, target: str, results: list[dict[str, Any]], met: bool | None
) -> dict[str, Any]:
    if not results:
        return {
            "figure": figure,
            "target": target,
            "result": "not run",
            "failures": "—",
            "met": None,
        }
    k = sum(bool(r["success"]) for r in results)
    return {
        "figure": figure,
        "target": target,
        "result": _rate(k, len(results)),
        "failures": _mix(results),
        "met": met,
        "caught": k,
        "throws": len(results),
    }


def _rate_row(out: Path, figure: str, name: str, target: float) -> dict[str, Any]:
    res = list(_results(out, name).values())
    met = _meets(sum(bool(r["success"]) for r in res), len(res), target) if res else None
    return _row(figure, f"≥ {100 * target:.0f} %", res, met)


def _drop_row(out: Path, figure: str, base: str, name: str, max_drop: float) -> dict[str, Any]:
    """``name`` against ``base`` on the same throws: met when the drop's point estimate is at most
    ``max_drop`` (the issue's "≤ N points below")."""
    a, b = _results(out, base), _results(out, name)
    seeds = sorted(set(a) & set(b))
    if not seeds:
        return _row(figure, f"≤ {100 * max_drop:.0f} points below", [], None)
    p = paired(a, b, seeds)
    drop = -p["diff_b_minus_a"]
    row = _row(
        figure, f"≤ {100 * max_drop:.0f} points below", [b[s] for s in seeds], drop <= max_drop
    )
    lo, hi = p["diff_ci95"]
    row["paired"] = (
        f"{100 * p['diff_b_minus_a']:+.1f} points [{100 * lo:+.1f}, {100 * hi:+.1f}], "
        f"+{p['b_only']}/−{p['a_only']}, p = {p['mcnemar_p']:.2g}"
    )
    return row


def _limits_row(out: Path, aim: str, ws: Workspace) -> dict[str, Any]:
    res = list(_results(out, f"D-{aim}").values())
    if not res:
        return _row(f"D {aim}", "≥ 85 % inside the workspace", [], None)
    pts = np.array([r["arrival_point_C_m"] for r in res], dtype=float)
    inside = ws.reachable_many(pts, closed=True)
    sub = [r for r, i in zip(res, inside, strict=True) if i]
    k = sum(bool(r["success"]) for r in sub)
    row = _row(
        f"D {aim}, arrival inside the closed-feet workspace",
        "≥ 85 %",
        sub,
        _meets(k, len(sub), 0.85) if sub else None,
    )
    ka = sum(bool(r["success"]) for r in res)
    row["paired"] = f"unconditional {_rate(ka, len(res))}; failures {_mix(res)}"
    return row


def _power_rows(out: Path) -> list[dict[str, Any]]:
    rows = []
    for name in ("D-center", "D-low"):
        res = [r for r in _results(out, name).values() if r["success"]]
        mech = [r["mean_power_mech_w"] for r in res if r.get("mean_power_mech_w") is not None]
        elec = [r["mean_power_elec_w"] for r in res if r.get("mean_power_elec_w") is not None]
        if not mech:
            rows.append(
                {
                    "figure": f"power, {name}",
                    "target": "≤ 15 W mech., ≤ 150 W el.",
                    "result": "not run",
                    "failures": "—",
                    "met": None,
                }
            )
            continue
        m, e = float(np.mean(mech)), float(np.mean(elec))
        rows.append(
            {
                "figure": f"mean power over the {len(mech)} catches, {name}",
                "target": "≤ 15 W mech., ≤ 150 W el.",
                "result": f"{m:.1f} W mechanical, {e:.0f} W electrical",
                "failures": "—",
                "met": m <= 15.0 and e <= 150.0,
            }
        )
    return rows


def _table1(out: Path) -> list[str]:
    lines = [
        "| throws, perception | controller | plane | min-distance | GMM | failures (all methods) "
        "| mech. power over catches, W |",
        "|---|---|---|---|---|---|---|",
    ]
    for folder in sorted(out.glob("table1-*")):
        _, style, perception, *ctl = folder.name.split("-")
        cells, allres, power = [], [], []
        for m in METHODS:
            res = list(_results(out, folder.name, m).values())
            allres += res
            cells.append(_rate(sum(bool(r["success"]) for r in res), len(res)) if res else "—")
            p = [r["mean_power_mech_w"] for r in res if r["success"] and r.get("mean_power_mech_w")]
            power.append(f"{np.mean(p):.1f}" if p else "—")
        label = "-".join(ctl).replace("paper-published", "paper, t_thresh 0.15 s")
        mix = _mix(allres) if allres else "—"
        lines.append(
            f"| {style}, {perception} | {label} | {' | '.join(cells)} | {mix} | "
            f"{' / '.join(power)} |"
        )
    within = []
    for ctl in ("paper", "paper-published"):
        for m in METHODS:
            res = list(_results(out, f"table1-lab-oracle-{ctl}", m).values())
            if res:
                lo, hi = wilson_interval(PAPER_TABLE_I[m], 50)
                r = sum(bool(x["success"]) for x in res) / len(res)
                within.append(
                    f"{ctl} {m}: {100 * r:.0f} % {'inside' if lo <= r <= hi else 'outside'} "
                    f"[{100 * lo:.0f}, {100 * hi:.0f}]"
                )
    if within:
        lines += [
            "",
            "The paper's controller against Table I's intervals (lab, oracle): "
            + "; ".join(within)
            + ".",
        ]
    return lines


def report(out: Path) -> dict[str, Any]:
    if not out.is_dir():
        raise InputError(f"{out} is not a folder; pass the OUT of scripts/evaluate_catch.sh")
    ws = Workspace(CatchFrame.from_kneel_keyframe())
    rows = [
        _rate_row(out, "D centre", "D-center", 0.95),
        _rate_row(out, "D centre, YOLO perception", "D-center-yolo", 0.90),
        _rate_row(out, "D low", "D-low", 0.85),
        *(_limits_row(out, aim, ws) for aim in ("left", "right", "up")),
        _rate_row(out, "D centre, casual throws", "D-center-casual", 0.85),
        _rate_row(out, "D centre, tumbling throws", "D-center-tumbling", 0.70),
        *(_rate_row(out, f"{o} centre", f"{o}-center", 0.97) for o in "ABC"),
        *(
            _drop_row(
                out,
                f"D centre, actuator delay {d} ms, not told",
                "D-center",
                f"D-delay-{d}ms",
                0.10,
            )
            for d in (0, 5, 10)
        ),
        *(
            _drop_row(
                out,
                f"D centre, actuator delay {d} ms, identified (calibrate delay)",
                "D-center",
                f"D-delay-{d}ms-told",
                0.05,
            )
            for d in (0, 5, 10)
        ),
        *(
            _drop_row(
                out,
                f"D centre, predicted arrival {off:+d} ms",
                "D-center",
                f"D-offset{off}ms",
                0.10,
            )
            for off in (-10, 10)
        ),
        *_power_rows(out),
    ]
    return {"rows": rows, "table1": _table1(out)}


def _markdown(rep: dict[str, Any]) -> str:
    lines = [
        "| figure | target | result [Wilson 95 %] | failures | paired / beside | met |",
        "|---|---|---|---|---|---|",
    ]
    for r in rep["rows"]:
        met = {True: "yes", False: "**no**", None: "—"}[r["met"]]
        lines.append(
            f"| {r['figure']} | {r['target']} | {r['result']} | {r['failures']} | "
            f"{r.get('paired', '—')} | {met} |"
        )
    return "\n".join([*lines, "", *rep["table1"]])


#: the figures' campaign folders, in the report's order (``--before``)
FIGURES: tuple[str, ...] = (
    "D-center", "D-center-yolo", "D-low", "D-left", "D-right", "D-up", "D-center-casual",
    "D-center-tumbling", "A-center", "B-center", "C-center",
    *(f"D-delay-{d}ms{told}" for told in ("", "-told") for d in (0, 5, 10)),
    "D-offset-10ms", "D-offset10ms",
)  # fmt: skip


def rebaseline(out: Path, before: Path) -> list[dict[str, Any]]:
    """Every figure of ``out`` against the same campaign in ``before``, paired by seed."""
    rows = []
    for name in FIGURES:
        a, b = _results(before, name), _results(out, name)
        seeds = sorted(set(a) & set(b))
        if not seeds:
            rows.append({"figure": name, "throws": 0})
            continue
        p = paired(a, b, seeds)
        ka = sum(bool(a[s]["success"]) for s in seeds)
        kb = sum(bool(b[s]["success"]) for s in seeds)
        lo, hi = p["diff_ci95"]
        rows.append({
            "figure": name, "throws": len(seeds), "before": _rate(ka, len(seeds)),
            "after": _rate(kb, len(seeds)), "before_only": p["a_only"], "after_only": p["b_only"],
            "mcnemar_p": p["mcnemar_p"], "diff_points": 100 * p["diff_b_minus_a"],
            "diff_ci95_points": [100 * lo, 100 * hi], "within_5": bool(lo >= -0.05 and hi <= 0.05),
            "failures_before": _mix([a[s] for s in seeds]),
            "failures_after": _mix([b[s] for s in seeds]),
        })  # fmt: skip
    return rows


def _rebaseline_markdown(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| figure | before | after | caught by one only (before / after) | McNemar p | "
        "paired difference [95 %] | within ±5 | failures before → after |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if not r["throws"]:
            lines.append(f"| {r['figure']} | not run | | | | | | |")
            continue
        lo, hi = r["diff_ci95_points"]
        lines.append(
            f"| {r['figure']} | {r['before']} | {r['after']} | {r['before_only']} / "
            f"{r['after_only']} | {r['mcnemar_p']:.2g} | {r['diff_points']:+.1f} "
            f"[{lo:+.1f}, {hi:+.1f}] | {'yes' if r['within_5'] else '**no**'} | "
            f"{r['failures_before']} → {r['failures_after']} |"
        )
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--before", type=Path, help="the same script's OUT on the tree before")
    args = ap.parse_args()
    if args.before is not None:
        if not args.before.is_dir():
            print(f"error: --before {args.before} is not a folder", file=sys.stderr)
            return 2
        rows = rebaseline(args.out, args.before)
        print(json.dumps(rows, indent=1) if args.json else _rebaseline_markdown(rows))
        return 0
    try:
        rep = report(args.out)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(rep, indent=1) if args.json else _markdown(rep))
    return 0


if __name__ == "__main__":
    sys.exit(main())
