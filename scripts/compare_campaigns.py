"""Compare the success rates of two campaigns method by method.

    .venv/bin/python scripts/compare_campaigns.py NEW_DIR OLD_DIR [--json]

Reads each folder's ``summary.json`` (``quadcatch campaign --out DIR``) and prints, for every
method both ran, successes / throws of each, the difference NEW − OLD in points with its
Newcombe 95 % interval and Fisher's exact two-sided p-value (``experiments.stats.compare_rates``),
and the failure reasons.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from quadcatch.errors import InputError
from quadcatch.experiments.campaign import SUMMARY_JSON_NAME
from quadcatch.experiments.stats import compare_rates


def load_summary(folder: Path) -> dict[str, Any]:
    path = folder / SUMMARY_JSON_NAME
    if not path.is_file():
        raise InputError(f"{path} not found; pass a folder written by `quadcatch campaign --out`")
    summary: dict[str, Any] = json.loads(path.read_text())
    return summary


def compare(new: dict[str, Any], old: dict[str, Any]) -> list[dict[str, Any]]:
    rows = []
    for method, a in new["methods"].items():
        b = old["methods"].get(method)
        if b is None or not a["n"] or not b["n"]:
            continue
        c = compare_rates(a["successes"], a["n"], b["successes"], b["n"])
        rows.append(
            {
                "method": method,
                "new": [a["successes"], a["n"]],
                "old": [b["successes"], b["n"]],
                "difference_points": 100 * c.difference,
                "ci95_points": [100 * c.ci95[0], 100 * c.ci95[1]],
                "fisher_p": c.p_value,
                "failures_new": a.get("failure_reasons", {}),
                "failures_old": b.get("failure_reasons", {}),
            }
        )
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("new", type=Path, help="a campaign folder")
    ap.add_argument("old", type=Path, help="the campaign folder to compare against")
    ap.add_argument("--json", action="store_true", help="one JSON list")
    args = ap.parse_args()
    try:
        rows = compare(load_summary(args.new), load_summary(args.old))
    except InputError as exc:
        print(f"compare_campaigns: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(rows))
        return 0
    for r in rows:
        print(
            f"{r['method']}: {r['new'][0]}/{r['new'][1]} vs {r['old'][0]}/{r['old'][1]}, "
            f"{r['difference_points']:+.0f} points (95 % CI {r['ci95_points'][0]:+.0f} to "
            f"{r['ci95_points'][1]:+.0f}), Fisher p = {r['fisher_p']:.2f}; failures "
            f"{r['failures_new']} vs {r['failures_old']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
