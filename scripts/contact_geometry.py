"""Where on the box the first foot lands, against the outcome: the probe's first-contact records
(``scripts/strategy_probe.py --json``, or the runs ``scripts/arrival_window.py`` saves) binned by
the contact's position relative to the box's centre in the plane of its flight (C's x–z, the
pinch axis y left out), split into the part **along** the box's velocity (> 0: the foot is ahead
of the centre, on the box's leading half) and the part **across** it (> 0: above the line the
centre travels on). A two-point pinch is a hinge about the line between the feet: friction
that stops the contact points acts at the across-offset from the centre of mass, so an offset
across the path spins the box about the hinge (angular momentum m v d about it), one along the
path does not.

    .venv/bin/python scripts/contact_geometry.py RUN.json [RUN.json ...] [--bin-cm 1] \
        [--by-object] [--cross=-6,-2,2,4,8 --cross-across=-3,-1.5,-0.75,0,1.5]

``--cross`` (along) with ``--cross-across`` adds the two-way table (bin edges in cm).

Training objects only (the probe refuses D).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from collections import Counter
from pathlib import Path

from quadcatch.experiments.stats import wilson_interval


def offsets(row: dict[str, object]) -> tuple[float, float] | None:
    """(along, across) of the first-touching foot relative to the box centre [m], or ``None``
    for a throw without a front-leg contact or a record without the fields."""
    rel, v = row.get("foot_rel_first_C_m"), row.get("box_v_first_C_m_s")
    if not isinstance(rel, list) or not isinstance(v, list):
        return None
    vx, vz = float(v[0]), float(v[2])
    speed = math.hypot(vx, vz)
    if speed < 1e-6:
        return None
    ux, uz = vx / speed, vz / speed
    rx, rz = float(rel[0]), float(rel[2])
    along = rx * ux + rz * uz
    # the unit normal to the velocity in x–z whose z is ≥ 0: "above" the centre's line
    nx, nz = (-uz, ux) if ux > 0 else (uz, -ux)
    return along, rx * nx + rz * nz


def _table(rows: list[tuple[float, bool, str | None]], bin_m: float, label: str) -> None:
    print(f"| {label} [cm] | caught [Wilson 95 %] | failures |")
    print("|---|---|---|")
    bins: dict[int, list[tuple[bool, str | None]]] = {}
    for value, ok, reason in rows:
        bins.setdefault(math.floor(value / bin_m), []).append((ok, reason))
    for k in sorted(bins):
        b = bins[k]
        n, c = len(b), sum(ok for ok, _ in b)
        lo, hi = wilson_interval(c, n)
        mix = ", ".join(f"{r} {m}" for r, m in Counter(r for ok, r in b if not ok).most_common())
        print(f"| [{100 * k * bin_m:+.0f}, {100 * (k + 1) * bin_m:+.0f}) | {c}/{n} = "
              f"{c / n:.0%} [{lo:.0%}, {hi:.0%}] | {mix or '—'} |")  # fmt: skip
    print()


def _edges(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"bin edges are cm, comma-separated, got {text!r}"
        ) from None
    if len(values) < 2 or values != sorted(values):
        raise argparse.ArgumentTypeError(f"give two or more increasing edges, got {text!r}")
    return values


def _cross(rows: list[tuple[float, float, bool]], along: list[float], across: list[float]) -> None:
    cols = list(itertools.pairwise(across))
    print("| along \\ across [cm] | " + " | ".join(f"[{a:+g}, {b:+g})" for a, b in cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for a0, a1 in itertools.pairwise(along):
        cells = []
        for c0, c1 in cols:
            hit = [ok for x, y, ok in rows if a0 <= 100 * x < a1 and c0 <= 100 * y < c1]
            cells.append(f"{sum(hit)}/{len(hit)}" if hit else "—")
        print(f"| [{a0:+g}, {a1:+g}) | " + " | ".join(cells) + " |")
    print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, nargs="+", help="probe JSON files")
    ap.add_argument("--bin-cm", type=float, default=1.0)
    ap.add_argument(
        "--by-object", action="store_true", help="the along-path table once per object as well"
    )
    ap.add_argument("--cross", type=_edges, metavar="CM,CM,...", help="along-path bin edges")
    ap.add_argument(
        "--cross-across",
        type=_edges,
        default=[-3.0, -1.5, -0.75, 0.0, 1.5],
        metavar="CM,...",
        help="across-path bin edges of the two-way table (default %(default)s)",
    )
    args = ap.parse_args()
    along, across, both, missing, total = [], [], [], 0, 0
    per_object: dict[str, list[tuple[float, bool, str | None]]] = {}
    for path in args.runs:
        try:
            rows = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            ap.error(f"{path}: not a probe's JSON ({exc})")
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            ap.error(f"{path}: not a probe's JSON list of throws (an arrival_window .args.json?)")
        if args.by_object:
            counts = {
                o: f"{sum(bool(r['success']) for r in rows if r['object'] == o)}/"
                f"{sum(r['object'] == o for r in rows)}"
                for o in sorted({str(r["object"]) for r in rows})
            }
            print(f"{path.name}: " + ", ".join(f"{o} {c}" for o, c in counts.items()))
        for row in rows:
            total += 1
            o = offsets(row)
            if o is None:
                missing += 1
                continue
            ok, reason = bool(row["success"]), row.get("reason")
            along.append((o[0], ok, reason))
            per_object.setdefault(str(row["object"]), []).append((o[0], ok, reason))
            across.append((o[1], ok, reason))
            both.append((o[0], o[1], ok))
    if not along:
        ap.error("no record has the first-contact fields (rerun the probe from this tree)")
    if args.by_object:
        print()
    print(f"{total} throws, {total - missing} with a front-leg contact\n")
    _table(along, args.bin_cm / 100.0, "along the path (> 0: foot ahead of the centre)")
    _table(across, args.bin_cm / 100.0, "across the path (> 0: foot above the centre's line)")
    if args.by_object:
        for name, rows_ in sorted(per_object.items()):
            _table(rows_, args.bin_cm / 100.0, f"object {name}: along the path")
    if args.cross:
        _cross(both, args.cross, args.cross_across)
    return 0


if __name__ == "__main__":
    sys.exit(main())
