"""The world before throw styles and the re-sourced contact, reproduced bit for bit: the same
campaigns run on an earlier revision (its defaults) and on this tree with
``throw_style = "tumbling"``, the unsourced contact ranges, the 0.25 ms physics step and the
``implicitfast`` integrator.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/old_world_check.py --rev 11b446a --out out/oldworld

The earlier revision is checked out into a temporary ``git worktree`` and run with this
environment's interpreter and ``PYTHONPATH`` pointing at its sources (the pinned dependencies are
the same). For each campaign (objects B and C, centre, GMM, oracle, both controllers; 10 throws
each unless told) it compares every throw's result field by field, leaving out the wall-clock
``timings`` and the two keys this tree adds to a record's ``throw`` (``release_quat_C``,
``style``). Exit 1 on any difference.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from quadcatch.experiments.campaign import RESULTS_NAME, CampaignConfig, run_campaign
from quadcatch.sim.contact import UNSOURCED_RANGES
from quadcatch.sim.episode_result import behaviour

sys.path.insert(0, str(Path(__file__).resolve().parent))
from paired_campaigns import load

ROOT = Path(__file__).resolve().parent.parent
#: the episode settings under which this tree is the earlier default world
OLD_WORLD: dict[str, Any] = {
    "throw_style": "tumbling",
    "sim_dt_s": 0.00025,
    "integrator": "implicitfast",
    "friction_response": "normal",
    "contact_ranges": {k: list(v) for k, v in dataclasses.asdict(UNSOURCED_RANGES).items()},
}
#: keys this tree adds to a record's ``throw``
NEW_THROW_KEYS = ("release_quat_C", "style")
CAMPAIGNS = [(obj, ctl) for obj in ("B", "C") for ctl in ("catch", "paper")]


def _records(folder: Path) -> dict[int, dict[str, Any]]:
    """seed → result (GMM), without the wall-clock timings, the tick path's name and this tree's
    new throw keys."""
    out = {}
    for seed, res in load(folder, "gmm").items():
        res = behaviour(res)
        res["throw"] = {k: v for k, v in res["throw"].items() if k not in NEW_THROW_KEYS}
        out[seed] = res
    return out


def _run_old(rev_tree: Path, out: Path, obj: str, ctl: str, throws: int, seed: int) -> None:
    env = {**os.environ, "PYTHONPATH": str(rev_tree / "src")}
    cmd = [
        sys.executable, "-c", "import sys; from quadcatch.cli.main import main; sys.exit(main())",
        "-q", "campaign", "--methods", "gmm", "--aim", "center", "--object", obj,
        "--perception", "oracle", "--controller", ctl, "--throws", str(throws),
        "--seed", str(seed), "--no-progress", "--out", str(out),
    ]  # fmt: skip
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", default="11b446a", help="the earlier revision (default 11b446a)")
    ap.add_argument("--out", type=Path, required=True, help="folder for both trees' campaigns")
    ap.add_argument("--throws", type=int, default=10)
    ap.add_argument("--seed", type=int, default=4242)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    same = total = 0
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "rev"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(tree),
                        args.rev], check=True)  # fmt: skip
        try:
            for obj, ctl in CAMPAIGNS:
                old_dir, new_dir = args.out / f"old-{obj}-{ctl}", args.out / f"new-{obj}-{ctl}"
                if not (old_dir / RESULTS_NAME).is_file():
                    _run_old(tree, old_dir, obj, ctl, args.throws, args.seed)
                cfg = CampaignConfig(
                    methods=("gmm",), aim="center", throws=args.throws, seed=args.seed,
                    object_name=obj, perception="oracle",
                    episode={**OLD_WORLD, "controller": ctl},
                )  # fmt: skip
                run_campaign(cfg, new_dir, workers=1, progress=False)
                old, new = _records(old_dir), _records(new_dir)
                diff = [s for s in old if old[s] != new.get(s)]
                same += len(old) - len(diff)
                total += len(old)
                caught = sum(bool(r["success"]) for r in new.values())
                print(f"{obj} {ctl}: {len(old) - len(diff)}/{len(old)} identical "
                      f"(caught {caught}); differing seeds: {diff}")  # fmt: skip
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           check=False)  # fmt: skip
    print(f"\n{same}/{total} throws identical to {args.rev}")
    return 0 if same == total else 1


if __name__ == "__main__":
    sys.exit(main())
