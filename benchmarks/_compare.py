"""Before/after in one invocation: run a benchmark script against several source trees,
interleaved, and take medians (the CPU is shared, so the trees must see the same load).

A benchmark that supports it takes ``--json`` (print one JSON object of figures) and
``--compare SRC [SRC ...]``: each SRC is a checkout (its ``src/`` is put first on PYTHONPATH;
``.`` is this tree). Round r runs the script once per tree, in an order that alternates from
round to round (A B, B A, A B, ...), so a slow spell hits both.

    git worktree add /tmp/perf-base 68709d8
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_episode.py --compare /tmp/perf-base .
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

THIS_TREE = Path(__file__).resolve().parent.parent


def tree_src(src: str) -> Path:
    """The ``src`` folder of a checkout (``.`` = this tree)."""
    root = THIS_TREE if src == "." else Path(src).resolve()
    path = root / "src"
    if not (path / "quadcatch").is_dir():
        raise SystemExit(f"{src}: no src/quadcatch there; give a checkout of the project")
    return path


def cpu_name() -> str:
    """The CPU's model name from /proc/cpuinfo (``unknown`` elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def median_us(fn: Any, n: int, repeats: int = 7, warmup: int = 50) -> float:
    """Median over ``repeats`` rounds of ``n`` calls of ``fn()`` of the thread CPU time per call
    [µs], after ``warmup`` calls (the per-call benchmarks' one timing rule)."""
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(repeats):
        t0 = time.thread_time()
        for _ in range(n):
            fn()
        out.append((time.thread_time() - t0) / n)
    return 1e6 * statistics.median(out)


def run_once(script: str, src: str, args: Sequence[str]) -> dict[str, Any]:
    """One run of ``script --json args`` with PYTHONPATH at ``src``'s tree; its JSON object.
    ``TREE@SETTINGS`` runs ``TREE`` with ``--set SETTINGS`` added (a benchmark that takes
    settings: the same tree under two settings, interleaved)."""
    tree, _, settings = src.partition("@")
    extra = ["--set", settings] if settings else []
    env = dict(os.environ, PYTHONPATH=str(tree_src(tree)), OMP_NUM_THREADS="1")
    proc = subprocess.run(
        [sys.executable, script, "--json", *args, *extra], env=env, capture_output=True, text=True
    )
    if proc.returncode != 0:
        raise SystemExit(f"{script} on {src} failed:\n{proc.stderr[-3000:]}")
    out = proc.stdout
    last: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return last


def interleaved(
    script: str, srcs: Sequence[str], args: Sequence[str], rounds: int
) -> dict[str, list[dict[str, Any]]]:
    """``rounds`` runs per tree, alternating the order each round; src → its runs."""
    runs: dict[str, list[dict[str, Any]]] = {s: [] for s in srcs}
    for r in range(rounds):
        order = list(srcs) if r % 2 == 0 else list(reversed(srcs))
        for s in order:
            print(f"  round {r + 1}/{rounds}: {s}", file=sys.stderr, flush=True)
            runs[s].append(run_once(script, s, args))
    return runs


def median_of(runs: list[dict[str, Any]], key: str) -> float:
    """Median over the runs of one figure."""
    return float(statistics.median(float(r[key]) for r in runs))


def table(
    runs: dict[str, list[dict[str, Any]]], rows: Sequence[tuple[str, str, str]], title: str
) -> str:
    """A markdown table: one row per (label, key, format), one column per tree, and the ratio of
    the last tree to the first."""
    srcs = list(runs)
    head = f"| {title} | " + " | ".join(srcs) + " | last / first |"
    lines = [head, "|---" * (len(srcs) + 2) + "|"]
    for label, key, fmt in rows:
        vals = [median_of(runs[s], key) for s in srcs]
        ratio = f"{vals[-1] / vals[0]:.2f}" if vals[0] else "—"
        lines.append(f"| {label} | " + " | ".join(format(v, fmt) for v in vals) + f" | {ratio} |")
    return "\n".join(lines)


Row = tuple[str, str, str]  # (label, key of the measurement, format)


def bench_main(
    script: str,
    doc: str | None,
    measure: Any,
    rows: Sequence[Row],
    width: int = 58,
    report: Any = None,
) -> None:
    """The command line every per-call benchmark shares: ``--json`` (one JSON object, what
    ``--compare`` reads back), ``--compare SRC…`` (the same benchmark on other trees, interleaved,
    one table), or a plain table of this tree's medians (or ``report(result)``'s own lines)."""
    import argparse

    ap = argparse.ArgumentParser(description=(doc or "").splitlines()[0] if doc else None)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--compare", nargs="+", metavar="SRC")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    if args.compare:
        runs = interleaved(script, args.compare, [], args.rounds)
        print(f"CPU: {cpu_name()}; {args.rounds} interleaved rounds per tree\n")
        print(table(runs, list(rows), "median per call, thread CPU"))
        return
    res = measure()
    if args.json:
        print(json.dumps(res))
        return
    if report is not None:
        report(res)
        return
    for label, key, fmt in rows:
        print(f"{label:<{width}} {res[key]:7{fmt}}")
