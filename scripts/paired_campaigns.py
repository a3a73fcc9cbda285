"""Compare campaigns run on the same throws (paired seeds): success with Wilson intervals, the
failure-reason mix, McNemar's exact p between neighbours, and the first-contact timing.

    .venv/bin/python scripts/paired_campaigns.py DIR_A DIR_B [DIR_C ...] [--method gmm] [--json]

Each DIR is a ``quadcatch campaign --out`` folder, or several joined by commas (one variant over
several objects, e.g. ``out/x-A,out/x-B,out/x-C``: the i-th folder of every variant is paired
with the i-th of the others). Throws are matched by their seed (campaigns with the same
``--seed`` and ``--throws`` throw the same throws); a seed missing from any folder is left out of
every comparison. Between neighbours: the throws caught by one only, McNemar's exact p and the
paired difference in success with its 95 % interval (Wald on the discordant pairs:
Δ = (b − c)/n, se = √(b + c − (b − c)²/n)/n). The first-contact time (the first touch of a
front calf or foot, relative to the object's true arrival at the catch plane) is read from each
result's ``extra.first_contact_minus_arrival_s`` where the episode recorded it.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from collections.abc import Hashable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.errors import DataError, InputError
from quadcatch.experiments.campaign import RESULTS_NAME
from quadcatch.experiments.stats import mcnemar_exact, wilson_interval

#: first-contact buckets relative to the true arrival [ms]: (label, lo, hi)
BUCKETS = (
    ("before arrival", -np.inf, 0.0),
    ("0-5 ms late", 0.0, 5.0),
    ("5-15 ms late", 5.0, 15.0),
    ("15-25 ms late", 15.0, 25.0),
    ("> 25 ms late", 25.0, np.inf),
)


def load(folder: Path, method: str) -> dict[int, dict[str, Any]]:
    """seed → result of ``method`` in ``folder``'s results file."""
    path = folder / RESULTS_NAME
    if not path.is_file():
        raise InputError(f"{path} not found; pass folders written by `quadcatch campaign --out`")
    out: dict[int, dict[str, Any]] = {}
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            raise DataError("not a JSON line", path=str(path), line=i) from None
        if rec.get("method") == method:
            out[int(rec["seed"])] = rec["result"]
    if not out:
        raise InputError(f"{path} holds no throw of method {method!r}")
    return out


def summarize(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Success with its interval, reasons, first-contact timing of a list of results."""
    n = len(results)
    k = sum(bool(r["success"]) for r in results)
    lo, hi = wilson_interval(k, n)
    reasons = Counter(r["reason"] for r in results if not r["success"])
    dt = [
        1e3 * r["extra"]["first_contact_minus_arrival_s"]
        for r in results
        if (r.get("extra") or {}).get("first_contact_minus_arrival_s") is not None
    ]
    timing: dict[str, Any] = {"n": len(dt)}
    if dt:
        q = np.percentile(dt, [25, 50, 75])
        timing.update(median_ms=float(q[1]), iqr_ms=[float(q[0]), float(q[2])])
        by: dict[str, Any] = {}
        for label, a, b in BUCKETS:
            sel = [
                bool(r["success"])
                for r in results
                if (r.get("extra") or {}).get("first_contact_minus_arrival_s") is not None
                and a <= 1e3 * r["extra"]["first_contact_minus_arrival_s"] < b
            ]
            by[label] = {"throws": len(sel), "caught": int(sum(sel))}
        timing["success_by_first_contact"] = by
    pens = [
        1e3 * r["extra"]["max_penetration_m"]
        for r in results
        if (r.get("extra") or {}).get("max_penetration_m") is not None
    ]
    out: dict[str, Any] = {
        "caught": k, "throws": n, "success_rate": k / n, "ci95": [lo, hi],
        "reasons": dict(reasons.most_common()), "first_contact": timing,
    }  # fmt: skip
    # the catch time the strategy acted on (frozen at the close) against the true arrival, and
    # how far the target at the close was from the true path: perception's part of the timing
    pred = [1e3 * (r["t_catch_s"] - r["t_arrival_s"]) for r in results
            if r.get("t_catch_s") is not None and r.get("t_arrival_s") is not None]  # fmt: skip
    if pred:
        q = np.percentile(pred, [25, 50, 75])
        out["predicted_minus_true_arrival_ms"] = {"median": float(q[1]), "iqr": [q[0], q[2]]}
    path = [100 * r["target_path_dist_m"] for r in results
            if r.get("target_path_dist_m") is not None]  # fmt: skip
    if path:
        out["target_path_distance_cm_median"] = float(np.median(path))
    power = [r["mean_power_mech_w"] for r in results if r["success"] and r.get("mean_power_mech_w")]
    out["mean_power_mech_w"] = float(np.mean(power)) if power else None
    if pens:
        out["max_penetration_mm"] = {
            "median": float(np.median(pens)),
            "p90": float(np.percentile(pens, 90)),
            "max": float(np.max(pens)),
        }
    return out


def load_group(group: str, method: str) -> dict[tuple[int, int], dict[str, Any]]:
    """(position in the group, seed) → result of ``method`` over a comma-separated group."""
    out: dict[tuple[int, int], dict[str, Any]] = {}
    for i, part in enumerate(p for p in str(group).split(",") if p):
        out.update({(i, s): r for s, r in load(Path(part), method).items()})
    return out


def paired(
    ra: Mapping[Hashable, dict[str, Any]],
    rb: Mapping[Hashable, dict[str, Any]],
    seeds: Sequence[Hashable],
) -> dict[str, Any]:
    """Two variants on the same throws (``seeds``, keys of both): the throws caught by one only,
    McNemar's exact p and the paired difference in success (B − A) with its 95 % interval."""
    a_only = sum(ra[s]["success"] and not rb[s]["success"] for s in seeds)
    b_only = sum(rb[s]["success"] and not ra[s]["success"] for s in seeds)
    n = len(seeds)
    diff = (b_only - a_only) / n
    se = float(np.sqrt(max(0.0, a_only + b_only - (b_only - a_only) ** 2 / n))) / n
    return {
        "a_only": a_only, "b_only": b_only, "mcnemar_p": mcnemar_exact(a_only, b_only),
        "diff_b_minus_a": diff, "diff_ci95": [diff - 1.96 * se, diff + 1.96 * se],
    }  # fmt: skip


def compare(folders: list[Path] | list[str], method: str) -> dict[str, Any]:
    runs = [load_group(str(f), method) for f in folders]
    seeds = sorted(set.intersection(*(set(r) for r in runs)))
    if not seeds:
        raise InputError("the campaigns share no seed; run them with the same --seed")
    out: dict[str, Any] = {"method": method, "paired_throws": len(seeds), "campaigns": []}
    for f, r in zip(folders, runs, strict=True):
        out["campaigns"].append({"folder": str(f), **summarize([r[s] for s in seeds])})
    pairs = []
    for i in range(len(folders) - 1):
        pairs.append({"a": str(folders[i]), "b": str(folders[i + 1]),
                      **paired(runs[i], runs[i + 1], seeds)})  # fmt: skip
    out["neighbours"] = pairs
    return out


def _print(rep: dict[str, Any]) -> None:
    print(f"method {rep['method']}, {rep['paired_throws']} paired throws")
    for c in rep["campaigns"]:
        lo, hi = c["ci95"]
        print(f"\n{c['folder']}: {c['caught']}/{c['throws']} = {c['success_rate']:.2f} "
              f"[{lo:.2f}, {hi:.2f}]")  # fmt: skip
        print("  failures: " + (", ".join(f"{k} {v}" for k, v in c["reasons"].items()) or "none"))
        t = c["first_contact"]
        if t["n"]:
            lo_ms, hi_ms = t["iqr_ms"]
            print(f"  first front contact − arrival: median {t['median_ms']:+.1f} ms, IQR "
                  f"[{lo_ms:+.1f}, {hi_ms:+.1f}] ms ({t['n']} throws)")  # fmt: skip
            for label, v in t["success_by_first_contact"].items():
                if v["throws"]:
                    print(f"    {label:>15}: {v['caught']}/{v['throws']} caught")
        if "predicted_minus_true_arrival_ms" in c:
            a = c["predicted_minus_true_arrival_ms"]
            d_cm = c.get("target_path_distance_cm_median", float("nan"))
            print(f"  catch time acted on − true arrival: median {a['median']:+.1f} ms, IQR "
                  f"[{a['iqr'][0]:+.1f}, {a['iqr'][1]:+.1f}] ms; target at the close from the "
                  f"true path: median {d_cm:.2f} cm")  # fmt: skip
        if "max_penetration_mm" in c:
            p = c["max_penetration_mm"]
            print(f"  deepest robot–object penetration per throw: median {p['median']:.1f} mm, "
                  f"90th pct {p['p90']:.1f} mm, max {p['max']:.1f} mm")  # fmt: skip
    for p in rep["neighbours"]:
        lo, hi = p["diff_ci95"]
        print(f"\n{p['a']} → {p['b']}: {p['a_only']} caught only by the first, {p['b_only']} only "
              f"by the second; McNemar exact p = {p['mcnemar_p']:.3g}; difference "
              f"{100 * p['diff_b_minus_a']:+.1f} points "
              f"[{100 * lo:+.1f}, {100 * hi:+.1f}]")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", help="campaign folders (or comma-joined groups)")
    ap.add_argument("--method", default="gmm")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        rep = compare(args.folders, args.method)
    except InputError as exc:
        print(f"paired_campaigns: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(rep))
    else:
        _print(rep)
    return 0


if __name__ == "__main__":
    sys.exit(main())
