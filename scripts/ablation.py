"""The closing strategy's ablation: the same paired throws for the paper's controller, the
earlier ``squeeze`` and each ingredient of the ``catch`` strategy added in turn (the searched
opening and closing threshold are those of ``catching/assets/catch_strategy.json``; the last row
adds the searched gains and height offset).

    OMP_NUM_THREADS=1 .venv/bin/python scripts/ablation.py --object D --throws 100 --seed 2026 \\
        --out out/ablation [--workers 2] [--remove]

With ``--remove`` the rows are the full default strategy (``width``) and the strategy with each
ingredient removed in turn (set back to the ``squeeze`` preset's value), McNemar's p against the
full one.

Each variant is one ``quadcatch campaign`` (GMM, centre throws, oracle perception, the contact
ensemble) in ``OUT/<n>-<variant>``, resumable; the table (success with its Wilson interval, the
failure mix, McNemar's exact p against the previous row, the first-contact timing, the mean
mechanical power over successes) comes from ``scripts/paired_campaigns.py``'s analysis.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from paired_campaigns import compare, load

from quadcatch.catching.presets import CONTROLLER_PRESETS, DEFAULT_CONTROLLER
from quadcatch.conventions import KD_CARTESIAN_N_S_M, KP_CARTESIAN_N_M, Y_OPENED_M
from quadcatch.experiments.campaign import CampaignConfig, run_campaign
from quadcatch.experiments.stats import mcnemar_exact

STIFF = {
    "kp_n_m": 2500.0,
    "kd_n_s_m": 60.0,
    "kp_closed_n_m": [2500.0, 1500.0, 2500.0],
    "kd_closed_n_s_m": [60.0, 8.0, 60.0],
}

#: (name, episode settings) in the order the ingredients are added
VARIANTS: list[tuple[str, dict[str, Any]]] = [
    ("paper", {"controller": "paper"}),
    ("squeeze", {"controller": "squeeze"}),
    ("squeeze+stiff-tracking", {"controller": "squeeze", "controller_overrides": STIFF}),
    (
        "+gravity-comp+approach-limit",
        {
            "controller": "squeeze",
            "controller_overrides": {
                **STIFF,
                "gravity_compensation": True,
                "approach_speed_m_s": 1.0,
            },
        },
    ),
    (
        "+searched opening and timing",
        {
            "controller": "squeeze",
            "controller_overrides": {
                **STIFF,
                "gravity_compensation": True,
                "approach_speed_m_s": 1.0,
                "t_thresh_s": 0.02124433091229972,
                "y_opened_m": 0.10873377500260874,
            },
        },
    ),
    ("catch (tuned)", {"controller": "catch"}),
]

#: (ingredient, the default ``width`` strategy's overrides that remove it: the ``squeeze``
#: preset's values; the measured width's row gives ``catch``). ``t_thresh_s`` is no ingredient
#: of it: with a measured width the close comes from the predicted contact, the threshold is only
#: the fallback without one.
REMOVALS: list[tuple[str, dict[str, Any]]] = [
    (
        "the measured width (opening, contact-time close)",
        {"open_margin_m": None, "contact_lead_s": None},
    ),
    ("stiff tracking (open)", {"kp_n_m": KP_CARTESIAN_N_M, "kd_n_s_m": KD_CARTESIAN_N_S_M}),
    ("gravity compensation", {"gravity_compensation": False}),
    ("approach speed limit", {"approach_speed_m_s": None}),
    ("searched opening", {"y_opened_m": Y_OPENED_M}),
    (
        "searched closed gains",
        {"kp_closed_n_m": CONTROLLER_PRESETS["squeeze"]["kp_closed_n_m"], "kd_closed_n_s_m": None},
    ),
    ("closed height offset", {"closed_offset_C_m": [0.0, 0.0, 0.0]}),
    ("deadline glide (the approach always at 1 m/s)", {"approach_deadline_s": None}),
]


def variants(remove: bool) -> list[tuple[str, dict[str, Any]]]:
    """The ablation's rows: ingredients added in turn, or (``remove``) the full default strategy
    and each ingredient removed from it."""
    if not remove:
        return VARIANTS
    return [(f"{DEFAULT_CONTROLLER} (full)", {"controller": DEFAULT_CONTROLLER})] + [
        (f"− {name}", {"controller": DEFAULT_CONTROLLER, "controller_overrides": over})
        for name, over in REMOVALS
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--object", default="D")
    ap.add_argument("--throws", type=int, default=100)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--aim", default="center")
    ap.add_argument("--perception", default="oracle", choices=("oracle", "yolo"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument(
        "--remove", action="store_true", help="remove each ingredient from the full strategy"
    )
    args = ap.parse_args()
    rows = variants(args.remove)
    folders = []
    for i, (name, episode) in enumerate(rows):
        cfg = CampaignConfig(
            methods=("gmm",), aim=args.aim, throws=args.throws, seed=args.seed,
            object_name=args.object, perception=args.perception, episode=episode,
        )  # fmt: skip
        slug = "".join(ch if ch.isalnum() or ch in "+-" else "" for ch in name.replace("−", "no-"))
        folder = args.out / f"{i}-{slug}"
        res = run_campaign(cfg, folder, workers=args.workers, progress=False)
        folders.append(folder)
        m = res.summary["methods"]["gmm"]
        print(f"{name}: {m['successes']}/{m['n']}", file=sys.stderr)
    rep = compare(folders, "gmm")
    print(f"object {args.object}, aim {args.aim}, {rep['paired_throws']} paired throws, seed "
          f"{args.seed}, GMM, {args.perception} perception, contact ensemble\n")  # fmt: skip
    against = "the full strategy" if args.remove else "previous"
    print(f"| variant | caught [Wilson 95 %] | McNemar p vs {against} | failures | first contact − "
          "arrival, median [IQR] ms | mean mech. power W |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    runs = [load(f, "gmm") for f in folders]
    seeds = sorted(set.intersection(*(set(r) for r in runs)))
    for i, ((name, _), c) in enumerate(zip(rows, rep["campaigns"], strict=True)):
        lo, hi = c["ci95"]
        if i == 0:
            p = "—"
        elif args.remove:
            full_only = sum(runs[0][s]["success"] and not runs[i][s]["success"] for s in seeds)
            this_only = sum(runs[i][s]["success"] and not runs[0][s]["success"] for s in seeds)
            p = f"{mcnemar_exact(full_only, this_only):.3g} (+{this_only}/−{full_only})"
        else:
            p = f"{rep['neighbours'][i - 1]['mcnemar_p']:.3g}"
        t = c["first_contact"]
        timing = (
            f"{t['median_ms']:+.1f} [{t['iqr_ms'][0]:+.1f}, {t['iqr_ms'][1]:+.1f}]"
            if t["n"]
            else "—"
        )
        fails = ", ".join(f"{k} {v}" for k, v in c["reasons"].items()) or "none"
        power = c.get("mean_power_mech_w")
        pw = "—" if power is None else f"{power:.1f}"
        print(f"| {name} | {c['caught']}/{c['throws']} = {c['success_rate']:.2f} "
              f"[{lo:.2f}, {hi:.2f}] | {p} | {fails} | {timing} | {pw} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
