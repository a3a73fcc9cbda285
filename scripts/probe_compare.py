"""Compare ``scripts/strategy_probe.py --json`` runs on the same throws (paired seeds): success
with its Wilson interval, per object, the throws each variant gains and loses against the first
file, McNemar's exact p and the failure mix.

    .venv/bin/python scripts/probe_compare.py BASE.json VARIANT.json [VARIANT.json ...] \
        [--tilt-deg 0,15,30,45,91]

``--tilt-deg`` adds each file's catches binned by the face tilt at the first contact (the angle
between the pinch line, C's y, and the nearest face normal of the box).

Throws are matched by (object, seed); a throw missing from the first file is an error.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.experiments.stats import mcnemar_exact, wilson_interval


def _rows(path: str) -> list[dict[str, Any]]:
    try:
        rows = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SystemExit(f"probe_compare: cannot read {path}: {exc}") from None
    if not isinstance(rows, list) or not rows:
        raise SystemExit(f"probe_compare: {path} holds no probe rows (strategy_probe.py --json)")
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "files", nargs="+", help="strategy_probe.py --json outputs; the first is the base"
    )
    ap.add_argument("--tilt-deg", default=None, metavar="DEG,DEG,...",
                    help="bin edges of the face tilt at first contact [deg]")  # fmt: skip
    args = ap.parse_args()
    edges: list[float] = []
    if args.tilt_deg:
        try:
            edges = [float(v) for v in args.tilt_deg.split(",") if v.strip()]
        except ValueError:
            ap.error(f"--tilt-deg takes degrees, comma-separated, got {args.tilt_deg!r}")
        if len(edges) < 2 or edges != sorted(edges):
            ap.error(f"--tilt-deg needs two or more increasing edges, got {args.tilt_deg!r}")
    base = {(r["object"], r["seed"]): bool(r["success"]) for r in _rows(args.files[0])}
    for path in args.files:
        rows = _rows(path)
        k, n = sum(bool(r["success"]) for r in rows), len(rows)
        lo, hi = wilson_interval(k, n)
        objects = sorted({r["object"] for r in rows})
        per = " ".join(
            f"{o} {sum(r['success'] for r in rows if r['object'] == o)}" for o in objects
        )
        try:
            gain = sum(1 for r in rows if r["success"] and not base[(r["object"], r["seed"])])
            lost = sum(1 for r in rows if not r["success"] and base[(r["object"], r["seed"])])
        except KeyError as exc:
            raise SystemExit(
                f"probe_compare: throw {exc} of {path} is not in {args.files[0]}"
            ) from None
        mix = Counter(r["reason"] for r in rows if not r["success"])
        sq = [1e3 * r["squeeze_after_arrival_s"] for r in rows
              if r.get("squeeze_after_arrival_s") is not None]  # fmt: skip
        sq_txt = ""
        if sq:
            lo_ms, med, hi_ms = np.percentile(sq, [0, 50, 100])
            sq_txt = (f"; squeeze − predicted arrival median {med:+.1f} ms "
                      f"[{lo_ms:+.1f}, {hi_ms:+.1f}]")  # fmt: skip
        power_txt = ""
        for key, unit in (("mean_power_mech_w", "W mech."), ("mean_power_elec_w", "W elec.")):
            vals = [r[key] for r in rows if r["success"] and r.get(key) is not None]
            if vals:
                power_txt += f"{'; power over catches ' if not power_txt else ', '}"
                power_txt += f"{float(np.mean(vals)):.1f} {unit}"
        print(
            f"{Path(path).stem}: {k}/{n} = {k / n:.2f} [{lo:.2f}, {hi:.2f}] ({per}); "
            f"vs base +{gain}/-{lost}, McNemar p = {mcnemar_exact(gain, lost):.3g}; "
            f"failures {dict(mix.most_common())}{sq_txt}{power_txt}"
        )
        ratios = [
            r["half_width_at_close_m"] / r["true_half_width_at_close_m"]
            for r in rows
            if r.get("half_width_at_close_m") and r.get("true_half_width_at_close_m")
        ]
        if ratios:
            q25, q50, q75 = np.percentile(ratios, [25, 50, 75])
            print(f"  measured / true half-width at the close: median {q50:.3f} "
                  f"[IQR {q25:.3f}, {q75:.3f}] over {len(ratios)} closes")  # fmt: skip
        if edges:
            cells = []
            for a, b in itertools.pairwise(edges):
                hit = [r["success"] for r in rows
                       if r.get("tilt_deg") is not None and a <= r["tilt_deg"] < b]  # fmt: skip
                cells.append(f"{a:g}–{b:g}° {sum(hit)}/{len(hit)}")
            print("  by face tilt at first contact: " + ", ".join(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
