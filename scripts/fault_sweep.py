"""Success against fault level: each camera / robot fault of :mod:`quadcatch.sim.faults` swept
on the same throws (paired seeds), plus the combination the reliability target names.

    .venv/bin/python scripts/fault_sweep.py --out out/faults [--throws 200] [--seed 2100]
        [--workers 2] [--backend local|ray [--ray-address ADDR]] [--object D]
        [--only drops,jitter]

Every level is one resumable campaign (oracle, GMM, the default controller, the contact
ensemble) in ``OUT/<study>-<level>``; the clean campaign is ``OUT/clean``. Writes
``OUT/fault_sweep.json``, ``OUT/fault_sweep.md`` (success, Wilson 95 % interval, McNemar's exact
p against clean, the failure mix, the safety counters beyond the clean episodes' and watchdog
trips) and ``OUT/fault_sweep.png``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections import Counter
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

from quadcatch.experiments.backends import BACKENDS, BackendConfig
from quadcatch.experiments.campaign import CampaignConfig, campaign_executor, run_campaign
from quadcatch.experiments.stats import mcnemar_exact, wilson_interval

#: study → (x label, [(level label, x value, faults)])
STUDIES: dict[str, tuple[str, list[tuple[str, float, dict[str, Any]]]]] = {
    "drops": ("independent frame drops [%]",
              [(f"{p:g}", 100 * p, {"drop_prob": p}) for p in (0.2, 0.4)]),
    "bursts": ("burst starts per frame [%] (mean 5 frames)",
               [(f"{p:g}", 100 * p, {"burst_prob": p, "burst_mean_frames": 5.0})
                for p in (0.05,)]),
    "jitter": ("delivery jitter ± [ms]",
               [(f"{j * 1e3:g}ms", 1e3 * j, {"jitter_s": j}) for j in (0.01, 0.02)]),
    "clock": ("timestamp error [ms]",
              [(f"{o * 1e3:g}ms", 1e3 * o, {"clock_offset_s": o}) for o in (0.01,)]),
    "false-positives": ("false positives per frame [%]",
                        [(f"{p:g}", 100 * p, {"false_positive_prob": p})
                         for p in (0.05, 0.2)]),
    "depth-holes": ("depth holes on the object per frame [%]",
                    [(f"{p:g}", 100 * p, {"depth_hole_prob": p}) for p in (0.3,)]),
    "stall": ("camera stall 0.1 s after release [ms]",
              [(f"{s * 1e3:g}ms", 1e3 * s, {"stall_at_s": 0.1, "stall_s": s})
               for s in (0.1,)]),
    "missed-cycles": ("missed command cycles [%]",
                      [(f"{p:g}", 100 * p, {"missed_cycle_prob": p}) for p in (0.05,)]),
    "combined": ("20 % drops + ±10 ms jitter + 5 % false positives",
                 [("target", 1.0, {"drop_prob": 0.2, "jitter_s": 0.01,
                                   "false_positive_prob": 0.05})]),
}  # fmt: skip


def _campaign(args: argparse.Namespace, faults: dict[str, Any], throws: int) -> CampaignConfig:
    episode: dict[str, Any] = {**args.episode, **({"faults": faults} if faults else {})}
    return CampaignConfig.from_dict(
        {
            "methods": ["gmm"],
            "throws": throws,
            "seed": args.seed,
            "object_name": args.object,
            "perception": "oracle",
            "episode": episode,
        }
    )


def _safety(rec: dict[str, Any]) -> Counter[str]:
    safety = (rec["result"].get("extra") or {}).get("safety") or {}
    return Counter({k: v for k, v in (safety.get("counts") or {}).items() if v})


def _row(name: str, level: str, x: float, recs: list[dict[str, Any]], clean: dict[int, bool],
         clean_counts: dict[int, Counter[str]]) -> dict[str, Any]:  # fmt: skip
    n = len(recs)
    ok = {r["index"]: bool(r["result"]["success"]) for r in recs}
    k = sum(ok.values())
    lo, hi = wilson_interval(k, n)
    b = sum(1 for i, s in ok.items() if clean.get(i) and not s)  # lost to the fault
    c = sum(1 for i, s in ok.items() if s and i in clean and not clean[i])  # gained
    reasons = Counter(r["result"]["reason"] for r in recs if not r["result"]["success"])
    counts: Counter[str] = Counter()
    base: Counter[str] = Counter()  # the same throws' counts without faults
    trips = 0
    for r in recs:
        counts.update(_safety(r))
        base.update(clean_counts.get(r["index"], Counter()))
        reason = ((r["result"].get("extra") or {}).get("safety") or {}).get("stop_reason")
        trips += bool(reason and "watchdog" in str(reason))
    beyond = {k2: counts.get(k2, 0) - base.get(k2, 0) for k2 in set(counts) | set(base)
              if counts.get(k2, 0) != base.get(k2, 0) and k2 != "torque"}  # fmt: skip
    return {
        "study": name, "level": level, "x": x, "n": n, "k": k, "rate": k / n if n else 0.0,
        "ci": [lo, hi], "lost": b, "gained": c,
        "p_vs_clean": mcnemar_exact(b, c) if name != "clean" else None,
        "reasons": dict(reasons.most_common()), "safety_counts": dict(counts),
        "safety_beyond_clean": beyond, "watchdog_trips": trips,
    }  # fmt: skip


def _markdown(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    out = [
        f"Fault sweep: object {args.object}, centre, oracle, GMM, default controller, contact "
        f"ensemble, seed {args.seed}; {args.throws} throws clean and combined, "
        f"{args.throws_study or args.throws} per single-fault level, all paired (`scripts/"
        f"fault_sweep.py --throws {args.throws} --throws-study {args.throws_study or args.throws} "
        f"--seed {args.seed}`).",
        "",
        "| fault | level | success [Wilson 95 %] | lost / gained vs clean | McNemar p "
        "| failure mix "
        "| safety-limit ticks beyond the same throws clean (torque clamps aside) "
        "| watchdog trips |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = "—" if r["p_vs_clean"] is None else f"{r['p_vs_clean']:.2g}"
        mix = ", ".join(f"{k} {v}" for k, v in r["reasons"].items()) or "—"
        beyond = ", ".join(f"{k} {v:+d}" for k, v in r["safety_beyond_clean"].items()) or "none"
        out.append(
            f"| {r['study']} | {r['level']} | {r['k']}/{r['n']} = {100 * r['rate']:.1f} % "
            f"[{100 * r['ci'][0]:.1f}, {100 * r['ci'][1]:.1f}] | {r['lost']} / {r['gained']} | "
            f"{p} | {mix} | {beyond} | {r['watchdog_trips']} |"
        )
    return "\n".join(out) + "\n"


def _plot(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    studies = [s for s in STUDIES if s != "combined" and any(r["study"] == s for r in rows)]
    clean = next(r for r in rows if r["study"] == "clean")
    ncol = 4
    nrow = max(1, -(-len(studies) // ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 2.8 * nrow), squeeze=False)
    for ax, s in zip(axes.flat, studies, strict=False):
        rs = [clean] + [r for r in rows if r["study"] == s]
        xs = [0.0] + [r["x"] for r in rs[1:]]
        ys = [100 * r["rate"] for r in rs]
        err = [[100 * (r["rate"] - r["ci"][0]) for r in rs], [100 * (r["ci"][1] - r["rate"])
                                                             for r in rs]]  # fmt: skip
        ax.errorbar(xs, ys, yerr=err, marker="o", capsize=3)
        ax.axhline(100 * clean["rate"] - 10, ls=":", c="0.5", lw=1)
        ax.set_xlabel(STUDIES[s][0], fontsize=8)
        ax.set_ylabel("success [%]")
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(studies) :]:
        ax.axis("off")
    fig.suptitle("success against fault level (dotted: 10 points below clean)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--throws", type=int, default=200, help="throws of clean and combined")
    ap.add_argument("--throws-study", type=int, default=None,
                    help="throws per single-fault level (default --throws): the first of the same "
                    "seeds, so still paired with clean")  # fmt: skip
    ap.add_argument("--seed", type=int, default=2100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--backend", choices=BACKENDS, default="local", help="local or ray")
    ap.add_argument("--ray-address", default=None, help="an existing Ray cluster (with ray)")
    ap.add_argument("--object", default="D")
    ap.add_argument("--only", default="", help="comma-separated studies (default: all)")
    ap.add_argument(
        "--episode", type=json.loads, default={}, metavar="JSON",
        help="EpisodeConfig settings under every campaign, e.g. "
        "'{\"friction_response\": \"normal\"}' (the world of the runs before 2026-12-24)",
    )  # fmt: skip
    args = ap.parse_args()
    chosen = [s for s in args.only.split(",") if s] or list(STUDIES)
    unknown = sorted(set(chosen) - set(STUDIES))
    if unknown:
        print(f"unknown studies {unknown}; choose from {', '.join(STUDIES)}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    plan = [("clean", "none", 0.0, {})] + [
        (s, lv, x, f) for s in chosen for (lv, x, f) in STUDIES[s][1]
    ]
    rows: list[dict[str, Any]] = []
    clean: dict[int, bool] = {}
    clean_counts: dict[int, Counter[str]] = {}
    pool = campaign_executor(BackendConfig(args.backend, args.workers, args.ray_address))
    try:
        for name, level, x, faults in plan:
            folder = args.out / ("clean" if name == "clean" else f"{name}-{level}")
            n = args.throws if name in ("clean", "combined") else (args.throws_study or args.throws)
            res = run_campaign(_campaign(args, faults, n), folder, executor=pool, progress=False)
            if name == "clean":
                clean = {r["index"]: bool(r["result"]["success"]) for r in res.records}
                clean_counts = {r["index"]: _safety(r) for r in res.records}
            row = _row(name, level, x, res.records, clean, clean_counts)
            rows.append(row)
            lo, hi = row["ci"]
            print(f"{name:>16} {level:>8}: {row['k']}/{row['n']} "
                  f"[{100 * lo:.0f}, {100 * hi:.0f}] %", flush=True)  # fmt: skip
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    (args.out / "fault_sweep.json").write_text(json.dumps(rows, indent=1) + "\n")
    md = _markdown(rows, args)
    (args.out / "fault_sweep.md").write_text(md)
    _plot(rows, args.out / "fault_sweep.png")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
