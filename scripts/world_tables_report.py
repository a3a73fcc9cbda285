"""The tables of ``scripts/world_tables.sh``, as markdown: Table I per throw style (both
controllers, oracle; YOLO where it ran) and the headline figure, each with its failure mix.

    .venv/bin/python scripts/world_tables_report.py OUT
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from quadcatch.errors import InputError
from quadcatch.experiments.campaign import RESULTS_NAME

sys.path.insert(0, str(Path(__file__).resolve().parent))
from paired_campaigns import load, summarize

METHODS = ("plane", "min-distance", "gmm")


def _load(folder: Path) -> dict[str, list[dict[str, Any]]]:
    """method → its results in a campaign folder (none when the folder has no results)."""
    if not (folder / RESULTS_NAME).is_file():
        return {}
    out = {}
    for m in METHODS:
        try:
            out[m] = list(load(folder, m).values())
        except InputError:  # the campaign ran other methods
            continue
    return out


def _cell(results: list[dict[str, Any]]) -> str:
    if not results:
        return "—"
    s = summarize(results)
    lo, hi = s["ci95"]
    return f"{100 * s['caught'] / s['throws']:.0f} ({100 * lo:.0f}–{100 * hi:.0f})"


def _mix(results: list[dict[str, Any]]) -> str:
    reasons = summarize(results)["reasons"] if results else {}
    return ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in reasons.items()) or "—"


def _power(results: list[dict[str, Any]]) -> str:
    p = [r["mean_power_mech_w"] for r in results if r["success"] and r.get("mean_power_mech_w")]
    return f"{sum(p) / len(p):.1f}" if p else "—"


def report(out: Path) -> str:
    lines = []
    styles = sorted(d.name for d in out.iterdir() if d.is_dir())
    lines.append("| style | controller, perception | plane | min-distance | GMM | failures (all "
                 "methods) | mech. power over catches, W (plane / min-d. / GMM) |")  # fmt: skip
    lines.append("|---|---|---|---|---|---|---|")
    for style in styles:
        for perception in ("oracle", "yolo"):
            for ctl in ("catch", "paper"):
                res = _load(out / style / f"table1-{perception}-{ctl}")
                if not res:
                    continue
                every = [r for m in METHODS for r in res.get(m, [])]
                cells = " | ".join(_cell(res.get(m, [])) for m in METHODS)
                power = " / ".join(_power(res.get(m, [])) for m in METHODS)
                lines.append(f"| {style} | `{ctl}`, {perception} | {cells} | {_mix(every)} "
                             f"| {power} |")  # fmt: skip
    lines.append("")
    lines.append("| style | D centre, GMM, oracle, 100 throws (seed 2026) | failures |")
    lines.append("|---|---|---|")
    for style in styles:
        res = _load(out / style / "D-center").get("gmm", [])
        if res:
            k = summarize(res)["caught"]
            lines.append(f"| {style} | {k}/{len(res)} = {_cell(res)} | {_mix(res)} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    args = ap.parse_args()
    if not args.out.is_dir():
        ap.error(f"{args.out} is not a folder written by scripts/world_tables.sh")
    print(report(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
