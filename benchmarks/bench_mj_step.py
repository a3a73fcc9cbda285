"""Where ``mj_step`` spends its time in a catch: the cost of one physics step on states captured
from oracle catch episodes, under the solver and collision options one might cut, each against
the episodes' own options in interleaved rounds; and what the step works on (contacts and
constraint rows per step, solver iterations, the body pairs in contact).

Each variant replays the same captured states (every third tick of ``--episodes`` centre throws
of object B: hand phase, flight, impact, hold), one ``mj_step`` each from the state, and takes
the thread CPU time per step minus the cost of setting the state. A variant's speed-up says what
it could save; whether it changes anything measurable is for the contact bench
(``benchmarks/bench_contact.py``) and the timestep convergence test
(``benchmarks/bench_timestep_convergence.py``) to say, and a paired campaign for outcomes.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_mj_step.py [--episodes 3] [--rounds 5]
"""

from __future__ import annotations

import argparse
import collections
import copy
import statistics
import time
from typing import Any

import mujoco
import numpy as np

from quadcatch.sim.episode import TickObserver, run_episode
from quadcatch.sim.episode_config import EpisodeConfig

State = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]


class _Capture(TickObserver):
    """Every third tick's state, and what the step worked on at each tick."""

    def __init__(self) -> None:
        self.states: list[State] = []
        self.ncon: list[int] = []
        self.nefc: list[int] = []
        self.niter: list[int] = []
        self.pairs: collections.Counter[tuple[str, str]] = collections.Counter()
        self.model: Any = None
        self._k = 0

    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        self.model = world.model

    def on_tick(self, world: Any, pipeline: Any) -> None:
        d, m = world.data, world.model
        self._k += 1
        if self._k % 3 == 0:
            self.states.append((d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy(), d.time))
        self.ncon.append(int(d.ncon))
        self.nefc.append(int(d.nefc))
        self.niter.append(int(d.solver_niter[0]))
        for i in range(d.ncon):
            c = d.contact[i]
            b1 = m.body(m.geom_bodyid[c.geom1]).name
            b2 = m.body(m.geom_bodyid[c.geom2]).name
            self.pairs[(b1, b2) if b1 <= b2 else (b2, b1)] += 1


def step_cost_us(model: Any, states: list[State]) -> float:
    """Thread CPU time of one ``mj_step`` from each state [µs], the state setting subtracted."""
    d = mujoco.MjData(model)
    clock = time.thread_time
    t0 = clock()
    for q, v, a, u, t in states:
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:], d.time = q, v, a, u, t
        mujoco.mj_step(model, d)
    total = clock() - t0
    t0 = clock()
    for q, v, a, u, t in states:
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:], d.time = q, v, a, u, t
    return 1e6 * (total - (clock() - t0)) / len(states)


def kneel_contacts(model: Any, state: State) -> None:
    """The contacts at the first captured state (the kneel, before the throw): each one's
    geoms, penetration and normal force — the robot's own support, which the step solves every
    tick."""
    d = mujoco.MjData(model)
    d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:], d.time = state
    mujoco.mj_forward(model, d)
    f = np.zeros(6)
    print(f"contacts at the kneel (t = {d.time:.3f} s):")
    for i in range(d.ncon):
        c = d.contact[i]
        mujoco.mj_contactForce(model, d, i, f)
        g1, g2 = model.geom(c.geom1).name, model.geom(c.geom2).name
        print(f"  {g1}–{g2}: condim {c.dim}, at x {c.pos[0]:+.3f} m, penetration "
              f"{-1e3 * c.dist:.1f} mm, normal force {f[0]:.1f} N")  # fmt: skip


def variants(model: Any) -> list[tuple[str, Any]]:
    """The episodes' model and the variants, each a copy with one option changed."""
    dis, en = mujoco.mjtDisableBit, mujoco.mjtEnableBit
    primal = int(en.mjENBL_PRIMALNOSLIP)
    changes: list[tuple[str, dict[str, int | float]]] = [
        ("the episodes' options", {}),
        ("no-slip pass off (noslip_iterations 0)", {"noslip_iterations": 0}),
        ("no-slip pass 1 iteration (from 3)", {"noslip_iterations": 1}),
        ("no-slip pass 2 iterations (from 3)", {"noslip_iterations": 2}),
        ("no-slip off, impratio 100 (from 10)", {"noslip_iterations": 0, "impratio": 100.0}),
        ("no-slip off, impratio 1000 (from 10)", {"noslip_iterations": 0, "impratio": 1000.0}),
        ("solver iterations 10 (from 50)", {"iterations": 10}),
        ("line search iterations 5 (from 20)", {"ls_iterations": 5}),
        ("tolerance 1e-6 (from 1e-8)", {"tolerance": 1e-6}),
        ("pyramidal friction cones", {"cone": int(mujoco.mjtCone.mjCONE_PYRAMIDAL)}),
        ("no-slip tolerance 1e-3 (from 1e-6)", {"noslip_tolerance": 1e-3}),
        ("primal no-slip (mjENBL_PRIMALNOSLIP)", {"enableflags": primal}),
        ("primal no-slip, 2 passes", {"enableflags": primal, "noslip_iterations": 2}),
        ("primal no-slip, 1 pass", {"enableflags": primal, "noslip_iterations": 1}),
        ("sleeping islands (mjENBL_SLEEP)", {"enableflags": int(en.mjENBL_SLEEP)}),
        ("no constraint islands", {"disableflags": int(dis.mjDSBL_ISLAND)}),
        ("no mid-phase (BVH) collision", {"disableflags": int(dis.mjDSBL_MIDPHASE)}),
        ("no implicit joint damping in Euler", {"disableflags": int(dis.mjDSBL_EULERDAMP)}),
        ("no warm start", {"disableflags": int(dis.mjDSBL_WARMSTART)}),
        ("no joint friction loss", {"disableflags": int(dis.mjDSBL_FRICTIONLOSS)}),
        ("no joint limits", {"disableflags": int(dis.mjDSBL_LIMIT)}),
        ("no robot–floor contacts (a floor; the object's kept)", {"robot_floor": 0}),
        ("no contacts at all (a floor)", {"disableflags": int(dis.mjDSBL_CONTACT)}),
        ("no constraints at all (a floor)", {"disableflags": int(dis.mjDSBL_CONSTRAINT)}),
    ]
    out = []
    for name, change in changes:
        m = copy.deepcopy(model)
        for key, value in change.items():
            if key == "robot_floor":  # the floor collides by contype/affinity only with the
                # robot; the object's floor contact is an explicit pair, kept
                floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
                m.geom_contype[floor] = m.geom_conaffinity[floor] = 0
            elif key == "disableflags":
                m.opt.disableflags |= int(value)
            elif key == "enableflags":
                m.opt.enableflags |= int(value)
            else:
                setattr(m.opt, key, value)
        out.append((name, m))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    cfg = EpisodeConfig(method="min-distance", object_name="B", perception="oracle")
    caps = []
    for seed in range(args.episodes):
        cap = _Capture()
        run_episode(cfg, seed=seed, observer=cap, log_ticks=False)
        caps.append(cap)
    model = caps[0].model
    states = [s for cap in caps for s in cap.states]
    o = model.opt
    print(f"model: nv {model.nv}, ngeom {model.ngeom}, explicit pairs {model.npair}; timestep "
          f"{o.timestep} s, solver {mujoco.mjtSolver(o.solver).name}, iterations {o.iterations}, "
          f"ls {o.ls_iterations}, noslip {o.noslip_iterations}, tolerance {o.tolerance:g}, "
          f"cone {mujoco.mjtCone(o.cone).name}")  # fmt: skip
    ncon = [n for cap in caps for n in cap.ncon]
    nefc = [n for cap in caps for n in cap.nefc]
    niter = [n for cap in caps for n in cap.niter]
    print(f"per step ({len(ncon)} ticks): contacts mean {np.mean(ncon):.1f} (max {max(ncon)}), "
          f"constraint rows mean {np.mean(nefc):.1f}, solver iterations mean {np.mean(niter):.1f} "
          f"(p95 {np.percentile(niter, 95):.0f}, max {max(niter)})")  # fmt: skip
    pairs: collections.Counter[tuple[str, str]] = collections.Counter()
    for cap in caps:
        pairs.update(cap.pairs)
    print("body pairs in contact (ticks):",
          ", ".join(f"{a}–{b} {n}" for (a, b), n in pairs.most_common(8)))  # fmt: skip
    kneel_contacts(model, states[0])
    models = variants(model)
    costs: dict[str, list[float]] = {name: [] for name, _ in models}
    for r in range(args.rounds):
        order = models if r % 2 == 0 else models[::-1]
        for name, m in order:
            costs[name].append(step_cost_us(m, states))
    base = statistics.median(costs[models[0][0]])
    print(f"\none mj_step from {len(states)} captured states, median of {args.rounds} interleaved "
          "rounds, thread CPU:\n")  # fmt: skip
    print("| variant | µs per step | × the episodes' |")
    print("|---|---|---|")
    for name, _ in models:
        med = statistics.median(costs[name])
        print(f"| {name} | {med:.1f} | {med / base:.2f} |")


if __name__ == "__main__":
    main()
