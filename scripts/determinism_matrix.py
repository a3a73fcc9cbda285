"""Behaviour fingerprint of the tree: short campaigns over the settings a refactor could break,
recorded so that two revisions can be compared throw by throw.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/determinism_matrix.py --out out/det-before
    ... change the code ...
    OMP_NUM_THREADS=1 .venv/bin/python scripts/determinism_matrix.py --out out/det-after \\
        --compare out/det-before/fingerprint.json

The matrix: perception oracle and YOLO × start kneel and stand-up × the shipped (``width``), the
``catch`` and the paper controller (object D, centre, GMM, 20 throws, campaign seed 20 unless
told). For each campaign it records the campaign id and every throw's result without its
wall-clock timings; ``--compare`` prints each campaign's id and the throws whose results
differ, and exits 1 on any difference.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

from quadcatch.experiments.campaign import CampaignConfig, run_campaign
from quadcatch.sim.episode_result import behaviour

#: (name, perception, episode settings)
MATRIX: list[tuple[str, str, dict[str, Any]]] = [
    (f"{perception}-{start}-{controller}", perception, {"start": start, "controller": controller})
    for perception in ("oracle", "yolo")
    for start in ("kneel", "standup")
    for controller in ("width", "catch", "paper")
]


def _fingerprint(record: dict[str, Any]) -> dict[str, Any]:
    result = behaviour(record["result"])  # without the timings and the tick path's name
    text = json.dumps(result, sort_keys=True, separators=(",", ":"))
    return {
        "index": record["index"],
        "seed": record["seed"],
        "success": result["success"],
        "reason": result["reason"],
        "sha256": hashlib.sha256(text.encode()).hexdigest()[:16],
    }


def run(out: Path, throws: int, seed: int, workers: int) -> dict[str, Any]:
    """Run the matrix into ``out`` (resumable) and return the fingerprint."""
    campaigns: dict[str, Any] = {}
    for name, perception, episode in MATRIX:
        cfg = CampaignConfig(
            methods=("gmm",), aim="center", throws=throws, seed=seed, object_name="D",
            perception=perception, episode=episode,
        )  # fmt: skip
        res = run_campaign(cfg, out / name, workers=workers, progress=False)
        throws_fp = [_fingerprint(r) for r in res.records]  # sorted by throw (one method)
        campaigns[name] = {
            "campaign_id": cfg.campaign_id,
            "caught": sum(t["success"] for t in throws_fp),
            "throws": throws_fp,
        }
        print(f"{name}: id {cfg.campaign_id}, caught {campaigns[name]['caught']}/{len(throws_fp)}")
    return {"throws": throws, "seed": seed, "campaigns": campaigns}


def compare(before: dict[str, Any], after: dict[str, Any]) -> int:
    """Print the differences; the number of differing campaigns."""
    bad = 0
    for name, b in before["campaigns"].items():
        a = after["campaigns"].get(name)
        if a is None:
            print(f"{name}: missing after")
            bad += 1
            continue
        diff = [
            (x["index"], x["reason"], y["reason"])
            for x, y in zip(b["throws"], a["throws"], strict=True)
            if x["sha256"] != y["sha256"]
        ]
        same_id = b["campaign_id"] == a["campaign_id"]
        print(
            f"{name}: id {'same' if same_id else 'CHANGED'} ({a['campaign_id']}), "
            f"{len(b['throws']) - len(diff)}/{len(b['throws'])} throws identical"
            + "".join(f"\n  throw {i}: {r0} -> {r1}" for i, r0, r1 in diff)
        )
        bad += bool(diff) or not same_id
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--throws", type=int, default=20)
    ap.add_argument("--seed", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--compare", type=Path, help="a fingerprint.json of another revision")
    args = ap.parse_args()
    fp = run(args.out, args.throws, args.seed, args.workers)
    (args.out / "fingerprint.json").write_text(json.dumps(fp, indent=1) + "\n", encoding="utf-8")
    if args.compare is None:
        return 0
    return 1 if compare(json.loads(args.compare.read_text(encoding="utf-8")), fp) else 0


if __name__ == "__main__":
    sys.exit(main())
