"""How wide is a closing strategy's timing window? The same A–C throws caught with every
predicted arrival handed to the controller shifted by each offset (``--arrival-offset-ms`` of
``scripts/strategy_probe.py``: a strategy that closes from the predicted time closes that much
later), for one or more strategies, with Wilson intervals, McNemar's exact p against the
unshifted run, and a plot.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/arrival_window.py OUT \\
        [--variant catch={}] [--variant 'width={"open_margin_m": 0.02, "contact_lead_s": 0}'] \\
        [--variant 'mindlin={"episode": {"friction_response": "mindlin"}}'] \\
        [--offsets -10,-5,0,5,10] [--throws 20] [--seed 5150] [--independent-objects] [--workers 2]

A variant's JSON is the controller's overrides; an ``"episode"`` entry in it is taken out and
handed to the probe as ``--episode`` (EpisodeConfig fields: another world for the same strategy).
``NAME=@SUMMARY.json#N`` takes trial N of a ``quadcatch tune strategy`` summary
(``NAME=@SUMMARY.json#N+JSON``: with JSON's overrides on top).

Each run is ``strategy_probe.py --controller catch --overrides JSON --json`` saved as
``OUT/<variant>_off<ms>.json`` with the run's settings beside it (``….args.json``): an existing
file is reused when its settings match (rerun to finish an interrupted table) and run again when
they do not; the table is printed and the plot written to ``OUT/arrival_window.png``. Training
objects only.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

from quadcatch.experiments.stats import mcnemar_exact, wilson_interval

HERE = Path(__file__).resolve().parent


def _search_trial(spec: str) -> dict[str, object]:
    """``SUMMARY.json#N``: trial N's overrides in a ``quadcatch tune strategy`` summary."""
    from quadcatch.experiments.strategy_search import overrides

    path, _, number = spec.partition("#")
    try:
        trials = json.loads(Path(path).read_text(encoding="utf-8"))["trials"]
        params = next(t["params"] for t in trials if t["number"] == int(number))
    except (OSError, ValueError, KeyError, TypeError, StopIteration) as exc:
        raise argparse.ArgumentTypeError(
            f"{spec!r} is not SUMMARY.json#TRIAL of a strategy search ({exc!r})"
        ) from None
    return overrides(params)


def _variant(text: str) -> tuple[str, dict[str, object]]:
    name, _, over = text.partition("=")
    if not name or not over:
        raise argparse.ArgumentTypeError(f"a variant is NAME=JSON, got {text!r}")
    base: dict[str, object] = {}
    if over.startswith("@"):  # @SUMMARY.json#N[+JSON]: a search's trial, JSON on top
        spec, plus, over = over[1:].partition("+")
        base = _search_trial(spec)
        over = over if plus else "{}"
    try:
        value = json.loads(over)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"variant {name}: {exc}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"variant {name}: the overrides must be a JSON object")
    return name, {**base, **value}


def _offsets(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"offsets are ms, comma-separated, got {text!r}") from None
    if not values or not all(abs(v) <= 100.0 for v in values):
        raise argparse.ArgumentTypeError(f"offsets must be within ±100 ms, got {text!r}")
    return values


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--variant", type=_variant, action="append", default=None)
    ap.add_argument(
        "--offsets",
        type=_offsets,
        default=[-10.0, -5.0, 0.0, 5.0, 10.0],
        help="ms, comma-separated",
    )
    ap.add_argument("--throws", type=int, default=20)
    ap.add_argument("--seed", type=int, default=5150)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--independent-objects",
        action="store_true",
        help="each object its own throws (strategy_probe.py --independent-objects)",
    )
    args = ap.parse_args()
    variants = args.variant or [("catch", {})]
    offsets = list(args.offsets)
    if 0.0 not in offsets:
        offsets.append(0.0)
    args.out.mkdir(parents=True, exist_ok=True)
    table: dict[str, dict[float, list[dict[str, object]]]] = {}
    for name, over in variants:
        for off in sorted(offsets):
            path = args.out / f"{name}_off{off:g}.json"
            sidecar = path.with_suffix(".args.json")
            run_args = {
                "variant": over,
                "offset_ms": off,
                "throws": args.throws,
                "seed": args.seed,
                "independent_objects": args.independent_objects,
            }
            stale = sidecar.exists() and json.loads(sidecar.read_text("utf-8")) != run_args
            if stale or not path.exists() or not path.stat().st_size:
                ctl = {k: v for k, v in over.items() if k != "episode"}
                cmd = [sys.executable, str(HERE / "strategy_probe.py"), "--controller", "catch",
                       "--throws", str(args.throws), "--seed", str(args.seed),
                       "--overrides", json.dumps(ctl), "--arrival-offset-ms", f"{off:g}",
                       "--episode", json.dumps(over.get("episode", {})),
                       "--workers", str(args.workers), "--json"]  # fmt: skip
                if args.independent_objects:
                    cmd.append("--independent-objects")
                rows = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
                path.write_text(rows, encoding="utf-8")
                sidecar.write_text(json.dumps(run_args), encoding="utf-8")
            table.setdefault(name, {})[off] = json.loads(path.read_text(encoding="utf-8"))
    print("| strategy | offset [ms] | caught [Wilson 95 %] | vs unshifted (+/−, McNemar p) "
          "| failures |")  # fmt: skip
    print("|---|---|---|---|---|")
    for name, runs in table.items():
        base = {(r["object"], r["seed"]): r["success"] for r in runs[0.0]}
        for off, rows in sorted(runs.items()):
            k, n = sum(bool(r["success"]) for r in rows), len(rows)
            lo, hi = wilson_interval(k, n)
            gain = sum(1 for r in rows if r["success"] and not base[(r["object"], r["seed"])])
            lost = sum(1 for r in rows if not r["success"] and base[(r["object"], r["seed"])])
            mix = ", ".join(f"{k_} {v}" for k_, v in Counter(
                str(r["reason"]) for r in rows if not r["success"]).most_common())  # fmt: skip
            print(f"| {name} | {off:+g} | {k}/{n} = {k / n:.0%} [{lo:.0%}, {hi:.0%}] | "
                  f"+{gain}/−{lost}, p = {mcnemar_exact(gain, lost):.2g} | {mix} |")  # fmt: skip
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    for name, runs in table.items():
        offs = sorted(runs)
        rates, los, his = [], [], []
        for off in offs:
            rows = runs[off]
            k, n = sum(bool(r["success"]) for r in rows), len(rows)
            lo, hi = wilson_interval(k, n)
            rates.append(k / n), los.append(k / n - lo), his.append(hi - k / n)
        ax.errorbar(offs, rates, yerr=[los, his], marker="o", capsize=3, label=name)
    ax.set_xlabel("predicted arrival handed to the controller, shifted by [ms]")
    ax.set_ylabel(f"caught (A–C, {args.throws} throws each)")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "arrival_window.png", dpi=120)
    print(f"plot: {args.out / 'arrival_window.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
