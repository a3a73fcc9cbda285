"""Oracle episodes per minute per core (target ≥ 120; issue 7 §5), with where the time goes.

Runs ``--n`` centre throws (min-distance, object B, oracle perception, no rendering, no log)
after one warm-up episode that compiles the world, in this single process (one core), and prints
the median wall time per episode, the throughput, and the median per-tick split in the
thread's CPU time (on a shared machine the wall clock also counts waiting for a core): the whole
tick loop, the physics alone (the time inside ``mujoco.mj_step``, timed by a thin wrapper; with
the compiled tick, the time inside its call, which holds the physics steps) and
the rest — the Python around the physics (pipeline, controller, safety layer, actuator model,
thrower, contacts, trace) — with the physics' share of a tick (Amdahl: the loop can get at most
1 / share faster without touching the physics). Also the episode's own split (pipeline /
command / step, ``result.timings``) and the oracle locator's median cost per frame.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_episode.py [--n 20] [--seed0 0]
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_episode.py --compare /tmp/perf-base . \\
        [--rounds 3] [--n 8]
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_episode.py --compare . \\
        .@noslip_iterations=0,impratio=1000      # the same tree under other episode settings

``--compare`` runs the same episodes on each tree (``benchmarks/_compare.py``: interleaved
rounds, medians) and says on how many seeds the results (``result.to_dict()`` without its
wall-clock timings) are identical between the first tree and each other.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _compare import cpu_name, interleaved, table


def oracle_cost_us(n: int = 2000) -> float:
    from quadcatch.perception.camera import CameraPose, Intrinsics
    from quadcatch.perception.frame import Frame
    from quadcatch.perception.oracle import OracleLocator
    from quadcatch.perception.sensor_model import SensorModel

    K = Intrinsics.from_hfov(640, 480, 90.0)
    pose = CameraPose.from_tilt(np.radians(10.0), (0.05, 0.0, 0.1))
    frame = Frame(0, 0.5, 0.58, None, None, K, pose.T, truth_p_C_m=np.array([1.8, 0.05, 0.3]))
    loc = OracleLocator(SensorModel(), np.random.default_rng(0))
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        loc.locate(frame)
        ts.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(ts)


def digest(result: Any) -> str:
    """SHA-256 of the result's JSON without its wall-clock timings and the tick path's name
    (what must not change between trees and paths)."""
    try:
        from quadcatch.sim.episode_result import behaviour
    except ImportError:  # a tree before 8fa45d4 (--compare): the same fields left out by hand
        d = result.to_dict()
        d.pop("timings", None)
        d.get("extra", {}).pop("tick_path", None)
    else:
        d = behaviour(result.to_dict())
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def parse_settings(text: str) -> dict[str, Any]:
    """``key=value,key=value`` → episode settings (values as JSON where they parse: numbers,
    booleans; else strings)."""
    out: dict[str, Any] = {}
    for item in filter(None, (p.strip() for p in text.split(","))):
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--set {text!r}: {item!r} is not key=value")
        try:
            out[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            out[key.strip()] = value.strip()
    return out


def episodes(n: int, seed0: int, settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run the warm-up and ``n`` episodes with the tick loop and ``mj_step`` timed."""
    import mujoco

    import quadcatch.sim.episode as ep

    base = {"method": "min-distance", "object_name": "B", "perception": "oracle"}
    cfg = ep.EpisodeConfig.from_mapping({**base, **(settings or {})})
    ep.run_episode(cfg, 10_000)  # warm-up: compiles and caches the world
    acc = {"physics": 0.0, "loop": 0.0, "loop_wall": 0.0}
    bare_step = mujoco.mj_step
    # the thread's CPU time: on a shared machine the wall clock also counts the waits for a core
    clock = time.thread_time

    def timed_step(m: Any, d: Any, *a: Any, **k: Any) -> None:
        t0 = clock()
        bare_step(m, d, *a, **k)
        acc["physics"] += clock() - t0

    # the compiled tick (quadcatch.sim.compiled_tick, since issue 33) calls mj_step from compiled
    # code: its whole call counts as physics (the actuator arithmetic inside it is ~0.1 µs a step)
    import quadcatch.sim.world as world_mod

    bare_substeps = getattr(world_mod, "run_substeps", None)

    def timed_substeps(*a: Any, **k: Any) -> None:
        t0 = clock()
        assert bare_substeps is not None
        bare_substeps(*a, **k)
        acc["physics"] += clock() - t0

    # the tick loop is timed from its start to its end, and mj_step only inside it (the throw
    # planner steps a flight model): before the steppable Episode (68709d8) the loop was the
    # function ``_tick_loop``; since, it runs between ``Episode.__init__`` and ``finish``
    def loop_begins() -> None:
        acc["physics"] = 0.0
        mujoco.mj_step = timed_step
        if bare_substeps is not None:
            world_mod.run_substeps = timed_substeps  # type: ignore[attr-defined]
        acc["w0"] = time.perf_counter()
        acc["t0"] = clock()

    def loop_ends() -> None:
        if mujoco.mj_step is timed_step:
            acc["loop"] = clock() - acc["t0"]
            acc["loop_wall"] = time.perf_counter() - acc["w0"]
            mujoco.mj_step = bare_step
            if bare_substeps is not None:
                world_mod.run_substeps = bare_substeps  # type: ignore[attr-defined]

    patched: list[tuple[Any, str, Any]] = []
    if hasattr(ep, "_tick_loop"):
        bare_loop = ep._tick_loop

        def timed_loop(*a: Any, **k: Any) -> Any:
            loop_begins()
            try:
                return bare_loop(*a, **k)
            finally:
                loop_ends()

        patched.append((ep, "_tick_loop", bare_loop))
        ep._tick_loop = timed_loop
    else:
        bare_init, bare_finish = ep.Episode.__init__, ep.Episode.finish

        def timed_init(self: Any, *a: Any, **k: Any) -> None:
            bare_init(self, *a, **k)
            loop_begins()

        def timed_finish(self: Any) -> Any:
            loop_ends()
            return bare_finish(self)

        patched += [(ep.Episode, "__init__", bare_init), (ep.Episode, "finish", bare_finish)]
        ep.Episode.__init__ = timed_init  # type: ignore[method-assign]
        ep.Episode.finish = timed_finish  # type: ignore[method-assign]
    rows = []
    try:
        for seed in range(seed0, seed0 + n):
            t0 = time.perf_counter()
            r = ep.run_episode(cfg, seed)
            wall = time.perf_counter() - t0
            ticks = r.timings["ticks"]
            rows.append(
                {
                    "seed": seed,
                    "wall_s": wall,
                    "ticks": ticks,
                    "tick_us": 1e6 * acc["loop"] / ticks,
                    "tick_wall_us": 1e6 * acc["loop_wall"] / ticks,
                    "physics_us": 1e6 * acc["physics"] / ticks,
                    "pipeline_us": r.timings["pipeline_us_per_tick"],
                    "command_us": r.timings["command_us_per_tick"],
                    "step_us": r.timings["physics_us_per_tick"],
                    "success": bool(r.success),
                    "digest": digest(r),
                }
            )
    finally:
        mujoco.mj_step = bare_step
        if bare_substeps is not None:
            world_mod.run_substeps = bare_substeps  # type: ignore[attr-defined]
        for owner, name, bare in patched:
            setattr(owner, name, bare)
    for row in rows:
        row["other_us"] = row["tick_us"] - row["physics_us"]
    med = {
        k: statistics.median(row[k] for row in rows)
        for k in ("wall_s", "ticks", "tick_us", "tick_wall_us", "physics_us", "other_us",
                  "pipeline_us", "command_us", "step_us")
    }  # fmt: skip
    med["physics_share"] = med["physics_us"] / med["tick_us"]
    med["caught"] = sum(row["success"] for row in rows)
    med["n"] = n
    med["oracle_us"] = oracle_cost_us()
    return {"median": med, "episodes": rows}


#: the per-tick components ``--components`` times: (label, module, class, methods); the time
#: inside each method per tick (wall clock, ``perf_counter``: two cheap calls per wrapped call;
#: run it on a quiet machine), the physics tick including the actuator model
COMPONENTS: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    ("perception + estimation", "quadcatch.catching.pipeline", "CatchPipeline", ("perceive",)),
    ("controller", "quadcatch.catching.controller.core", "CatchController", ("step",)),
    ("safety layer", "quadcatch.robot.safety.wrapper", "SafeRobot", ("command",)),
    ("physics tick (actuator + mj_step)", "quadcatch.sim.world", "World", ("step_control",)),
    ("measured state", "quadcatch.sim.world", "World", ("measured_state",)),
    ("contact check", "quadcatch.sim.object_contacts", "ObjectContacts", ("touching",)),
    ("thrower", "quadcatch.sim.thrower.hand", "Thrower", ("before_step", "after_step")),
    ("trace", "quadcatch.sim.episode_result", "EpisodeTrace", ("record",)),
)


def components(n: int, seed0: int, settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """The per-tick cost of each of :data:`COMPONENTS` [µs] (medians over ``n`` episodes), and
    the episode's setup (world reset, throw plan, perception, pipeline) and finish per episode
    [ms] (what a campaign pays besides the ticks)."""
    import importlib

    import quadcatch.sim.episode as ep

    base = {"method": "min-distance", "object_name": "B", "perception": "oracle"}
    cfg = ep.EpisodeConfig.from_mapping({**base, **(settings or {})})
    ep.run_episode(cfg, 10_000)  # warm-up
    clock = time.perf_counter
    acc: dict[str, float] = {}
    patched: list[tuple[Any, str, Any]] = []

    def timed(label: str, bare: Any) -> Any:
        def call(*a: Any, **k: Any) -> Any:
            t0 = clock()
            try:
                return bare(*a, **k)
            finally:
                acc[label] += clock() - t0

        return call

    for label, module, cls_name, methods in COMPONENTS:
        owner = getattr(importlib.import_module(module), cls_name)
        for name in methods:
            bare = getattr(owner, name)
            patched.append((owner, name, bare))
            setattr(owner, name, timed(label, bare))
    rows = []
    try:
        for seed in range(seed0, seed0 + n):
            acc.update(dict.fromkeys((c[0] for c in COMPONENTS), 0.0))
            t0 = clock()
            e = ep.Episode(cfg, seed)
            t1 = clock()
            while not e.tick():
                pass
            t2 = clock()
            r = e.finish()
            t3 = clock()
            ticks = r.timings["ticks"]
            row = {label: 1e6 * v / ticks for label, v in acc.items()}
            row["the ticks, whole [µs]"] = 1e6 * (t2 - t1) / ticks
            row["setup [ms per episode]"] = 1e3 * (t1 - t0)
            row["finish [ms per episode]"] = 1e3 * (t3 - t2)
            rows.append(row)
    finally:
        for owner, name, bare in patched:
            setattr(owner, name, bare)
    med = {k: statistics.median(row[k] for row in rows) for k in rows[0]}
    return {"median": med, "episodes": rows}


def print_single(res: dict[str, Any]) -> None:
    m = res["median"]
    print(f"oracle episodes: n={m['n']}, median wall {m['wall_s']:.3f} s per episode, "
          f"median {m['ticks']:.0f} ticks ({m['caught']}/{m['n']} caught)")  # fmt: skip
    print(f"throughput: {60.0 / m['wall_s']:.0f} episodes/min/core (target >= 120)")
    print(f"per tick (median, thread CPU time): whole loop {m['tick_us']:.0f} us = physics "
          f"(mj_step) {m['physics_us']:.0f} us + the rest {m['other_us']:.0f} us; physics share "
          f"{m['physics_share']:.2f} (Amdahl: at most {1 / m['physics_share']:.2f}x faster "
          "without touching the physics)")  # fmt: skip
    print(f"episode's own split (median): pipeline {m['pipeline_us']:.0f} us, command (safety "
          f"layer + actuator input) {m['command_us']:.0f} us, step (actuator model + physics + "
          f"state) {m['step_us']:.0f} us")  # fmt: skip
    print(f"oracle locator: median {m['oracle_us']:.0f} us per frame")


def compare_components(srcs: list[str], rounds: int, n: int, seed0: int) -> None:
    """:func:`components` on each tree, interleaved: a table of every component's median."""
    runs: dict[str, list[dict[str, Any]]] = {s: [] for s in srcs}
    for r in range(rounds):
        args = ["--components", "--n", str(n), "--seed0", str(seed0 + r * n)]
        order = srcs if r % 2 == 0 else list(reversed(srcs))
        one = interleaved(__file__, order, args, 1)
        for s in srcs:
            runs[s].extend(row for run in one[s] for row in run["episodes"])
    keys = [c[0] for c in COMPONENTS] + [
        "the ticks, whole [µs]", "setup [ms per episode]", "finish [ms per episode]"
    ]  # fmt: skip
    print(f"CPU: {cpu_name()}; {rounds} rounds × {n} oracle episodes per tree, interleaved\n")
    print(table(runs, [(k if "[" in k else f"{k} [µs]", k, ".1f") for k in keys],
                "median per tick (wall clock)"))  # fmt: skip


def compare(srcs: list[str], rounds: int, n: int, seed0: int) -> None:
    # each round runs different seeds (seed0 + r·n ...) on every tree: the per-seed results pair
    runs: dict[str, list[dict[str, Any]]] = {s: [] for s in srcs}
    for r in range(rounds):
        args = ["--n", str(n), "--seed0", str(seed0 + r * n)]
        one = (
            interleaved(__file__, srcs, args, 1)
            if r % 2 == 0
            else interleaved(__file__, list(reversed(srcs)), args, 1)
        )
        for s in srcs:
            runs[s].extend(one[s])
    flat = {s: [row for run in runs[s] for row in run["episodes"]] for s in srcs}
    per_tick = {s: [row for row in flat[s]] for s in srcs}
    print(f"CPU: {cpu_name()}; {rounds} rounds × {n} oracle episodes per tree, interleaved\n")
    print(table(per_tick, [
        ("whole tick, CPU [µs]", "tick_us", ".1f"),
        ("physics, inside mj_step, CPU [µs]", "physics_us", ".1f"),
        ("the rest (non-physics), CPU [µs]", "other_us", ".1f"),
        ("whole tick, wall [µs]", "tick_wall_us", ".1f"),
        ("episode's pipeline [µs]", "pipeline_us", ".1f"),
        ("episode's command [µs]", "command_us", ".1f"),
        ("episode's step (actuator + physics + state) [µs]", "step_us", ".1f"),
        ("wall per episode [s]", "wall_s", ".3f"),
    ], "median per tick"))  # fmt: skip
    for s in srcs:
        rows = flat[s]
        share = statistics.median(r["physics_us"] for r in rows) / statistics.median(
            r["tick_us"] for r in rows
        )
        caught = sum(r["success"] for r in rows)
        print(f"\n{s}: physics share of a tick {share:.2f} (Amdahl bound {1 / share:.2f}x); "
              f"{caught}/{len(rows)} caught")  # fmt: skip
    wall0 = statistics.median(r["wall_s"] for r in flat[srcs[0]])
    for s in srcs[1:]:
        wall = statistics.median(r["wall_s"] for r in flat[s])
        # the episode with every non-physics microsecond of its ticks gone (the setup kept): how
        # far making the rest cheaper alone can take the throughput
        floor = statistics.median(r["wall_s"] - r["ticks"] * r["other_us"] * 1e-6 for r in flat[s])
        print(f"episodes per minute, {s} / {srcs[0]}: {wall0 / wall:.2f}x; with the rest of its "
              f"ticks at zero (setup kept): at most {wall0 / floor:.2f}x")  # fmt: skip
    base = {r["seed"]: r["digest"] for r in flat[srcs[0]]}
    for s in srcs[1:]:
        same = sum(base.get(r["seed"]) == r["digest"] for r in flat[s])
        diff = [r["seed"] for r in flat[s] if base.get(r["seed"]) != r["digest"]]
        print(f"identical results {srcs[0]} vs {s}: {same}/{len(flat[s])} seeds"
              + (f" (differ: {diff})" if diff else ""))  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="one JSON object (for --compare)")
    ap.add_argument("--compare", nargs="+", metavar="SRC", help="checkouts to compare ('.' = this)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument(
        "--set", default="", metavar="KEY=VALUE,…",
        help="episode settings (EpisodeConfig fields); with --compare, SRC@KEY=VALUE,… runs SRC "
        "with them (e.g. --compare . .@noslip_iterations=0,impratio=1000)",
    )  # fmt: skip
    ap.add_argument(
        "--components", action="store_true",
        help="the per-tick cost of each component (pipeline, controller, safety layer, physics "
        "tick, measured state, contact check, thrower, trace) and the setup per episode",
    )  # fmt: skip
    args = ap.parse_args()
    if args.compare:
        run = compare_components if args.components else compare
        run(args.compare, args.rounds, args.n, args.seed0)
        return
    if args.components:
        res = components(args.n, args.seed0, parse_settings(args.set))
        if args.json:
            print(json.dumps(res))
        else:
            for k, v in res["median"].items():
                print(f"{k:40s} {v:8.1f}" + ("" if "[" in k else " us per tick"))
        return
    res = episodes(args.n, args.seed0, parse_settings(args.set))
    if args.json:
        print(json.dumps(res))
        return
    print_single(res)
    print(f"load reference: sum(range(1000)) takes {load_reference_us():.1f} us here")


def load_reference_us() -> float:
    """Best-of-5 cost of ``sum(range(1000))`` here: a CPU-load yardstick, so that runs under
    different load (2 shared cores) can be compared."""
    import timeit

    return 1e6 * min(timeit.repeat("sum(range(1000))", number=5000, repeat=5)) / 5000


if __name__ == "__main__":
    main()
