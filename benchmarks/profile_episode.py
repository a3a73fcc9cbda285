"""Where one oracle episode's time goes: cProfile of ``--n`` centre throws (min-distance, object
B, oracle perception, the default ``catch`` controller) after a warm-up episode, the top
functions by their own time (a markdown table).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/profile_episode.py [--n 3] [--top 15]
    PYTHONPATH=/tmp/perf-base/src OMP_NUM_THREADS=1 .venv/bin/python benchmarks/profile_episode.py

cProfile adds a fixed cost to every Python call, so small functions look dearer than they are;
the table says where the calls are, ``bench_episode.py`` what they cost.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3)
    ap.add_argument("--top", type=int, default=15)
    args = ap.parse_args()
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    cfg = EpisodeConfig(method="min-distance", object_name="B", perception="oracle")
    run_episode(cfg, 10_000)  # warm-up: compiles and caches the world
    prof = cProfile.Profile()
    prof.enable()
    ticks = 0
    for seed in range(args.n):
        ticks += int(run_episode(cfg, seed).timings["ticks"])
    prof.disable()
    st = pstats.Stats(prof)
    total = st.total_tt  # type: ignore[attr-defined]
    rows = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[: args.top]  # type: ignore[attr-defined]
    print(f"{args.n} episodes, {ticks} ticks, {total:.2f} s under cProfile\n")
    print("| function | calls | own time [s] | share | per tick [µs] |")
    print("|---|---|---|---|---|")
    for (path, line, name), (_, ncalls, tottime, _cum, _) in rows:
        where = name if path == "~" else f"{os.path.basename(path)}:{line} {name}"
        print(f"| `{where}` | {ncalls} | {tottime:.3f} | {tottime / total:.1%} | "
              f"{1e6 * tottime / ticks:.1f} |")  # fmt: skip


if __name__ == "__main__":
    main()
