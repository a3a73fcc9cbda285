"""Probe a closing-strategy idea on the training objects before it earns a place: paired throws of
A, B and C with controller overrides, optionally fed the object's *true* lateral half-width from
the simulator (an upper bound on what a width measurement could give), and the mechanics of every
first contact.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/strategy_probe.py \\
        [--controller squeeze] [--overrides '{"kp_n_m": 2500}'] [--width now|lagged] \\
        [--episode '{"actuator_delay_s": 0.01}'] [--arrival-offset-ms 5] \\
        [--throws 20] [--seed 7] [--objects A,B,C] [--independent-objects] [--workers 2] [--json]

``--width now`` gives the controller the box's current lateral half-extent (its true pose and
size: simulator truth no robot has) at every tick until it closes; ``--width lagged`` the one
0.1 s earlier — what a perfect detector would report through the pipeline's latency. Never
used by the shipped strategy: it measures whether a width-aware opening could pay at all.

Prints successes per object, the failure mix, and success by the contact's restitution, by the
box face's tilt at the first front contact (the angle between C's y and the box axis nearest it)
and by where the box centre was relative to the first foot along x. Uses the training objects
only; D is refused.
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing as mp
import sys
from collections import Counter
from typing import Any

import numpy as np

from quadcatch.conventions import TRAINING_OBJECTS
from quadcatch.experiments.campaign import throw_seeds


def half_width_true(world: Any) -> float:
    """The box's lateral (C y) half-extent now, from its true pose and size [m]."""
    from quadcatch.sim.objects import OBJECT_GEOM

    m, d = world.model, world.data
    g = m.geom(OBJECT_GEOM).id
    R = d.geom_xmat[g].reshape(3, 3)
    y_C = world.T_world_C[:3, 1]
    return float(np.sum(np.abs(y_C @ R) * m.geom_size[g]))


def pinch_rows_true(world: Any, horizontal: bool) -> np.ndarray:
    """The feet's directions from the catch point (rows FR, FL) along the box axis nearest C's y,
    from its true pose (simulator truth): ``horizontal`` keeps only its part in C's x–y plane
    (the box's yaw), otherwise the whole axis (yaw and roll)."""
    from quadcatch.sim.objects import OBJECT_GEOM

    g = world.model.geom(OBJECT_GEOM).id
    Rb = world.T_world_C[:3, :3].T @ world.data.geom_xmat[g].reshape(3, 3)
    k = int(np.argmax(np.abs(Rb[1, :])))
    n = Rb[:, k] * np.sign(Rb[1, k])
    if horizontal:
        n = np.array([n[0], n[1], 0.0])
    n = n / np.linalg.norm(n)
    return np.array([-n, n])


class Probe:
    """Tick observer: feeds the true width (when asked) and records the first front contacts."""

    def __init__(self, width: str | None, pinch_axis: str | None = None) -> None:
        self.width = width
        self.pinch_axis = pinch_axis

    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        from quadcatch.robot.go1_constants import body_name
        from quadcatch.sim.objects import OBJECT_GEOM

        m = world.model
        self.thrower, self.history, self.first = thrower, [], {}
        self.tilt: float | None = None
        self.at_close: tuple[float | None, float] | None = None
        self.squeeze: tuple[float, float] | None = None
        self.touch: float | None = None
        self.geom = m.geom(OBJECT_GEOM).id
        self.dof = int(m.jnt_dofadr[m.body_jntadr[m.geom_bodyid[self.geom]]])
        self.sides = {
            m.body(body_name("FL", "calf")).id: "L",
            m.body(body_name("FR", "calf")).id: "R",
        }

    def on_tick(self, world: Any, pipeline: Any) -> None:
        from quadcatch.robot import kinematics as K

        ctl = pipeline.controller
        if self.thrower.released:
            self.history.append(half_width_true(world))
        t_touch = getattr(ctl, "t_touch_s", None)
        if t_touch is not None and self.touch is None and ctl.t_catch_s is not None:
            self.touch = t_touch - ctl.t_catch_s
        t_sq = getattr(ctl, "t_squeeze_s", None)
        if t_sq is not None and self.squeeze is None and ctl.t_catch_s is not None:
            self.squeeze = (t_sq - ctl.t_catch_s, t_sq - (ctl.t_close_s or t_sq))
        if ctl.closed and self.at_close is None and self.history:
            self.at_close = (ctl.half_width_m, self.history[-1])
        if (
            self.width in ("now", "lagged")
            and not ctl.closed
            and pipeline.estimator.started
            and self.history
        ):
            lag = 0 if self.width == "now" else 100
            ctl.target.half_width = self.history[max(0, len(self.history) - 1 - lag)]
        if self.pinch_axis is not None and not ctl.closed and pipeline.estimator.started:
            ctl.lateral_rows = pinch_rows_true(world, horizontal=self.pinch_axis == "yaw")
        if not self.thrower.released:
            return
        m, d = world.model, world.data
        for i in range(d.ncon):
            c = d.contact[i]
            if self.geom not in (c.geom1, c.geom2):
                continue
            other = c.geom2 if c.geom1 == self.geom else c.geom1
            side = self.sides.get(int(m.geom_bodyid[other]))
            if side is None or side in self.first:
                continue
            st = world.measured_state()
            R, p = ctl._pose.pose(st)
            leg, sl = ("FL", slice(3, 6)) if side == "L" else ("FR", slice(0, 3))
            foot = R @ K.foot_position(leg, st.q_rad[sl]) + p
            box = self.thrower.object_C(d)
            v_C = world.T_world_C[:3, :3].T @ d.qvel[self.dof : self.dof + 3]
            self.first[side] = (float(d.time), float(box[0] - foot[0]),
                                (foot - box).tolist(), v_C.tolist())  # fmt: skip
            if self.tilt is None:
                Rb = world.T_world_C[:3, :3].T @ d.geom_xmat[self.geom].reshape(3, 3)
                self.tilt = float(np.degrees(np.arccos(np.max(np.abs(Rb[1, :])))))


Job = tuple[str, int, str, dict[str, Any], str | None, dict[str, Any], float, str | None]


def _run(job: Job) -> dict[str, Any]:
    from quadcatch.config import from_mapping
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    obj, seed, controller, over, width, episode, offset_s, pinch_axis = job
    probe = Probe(width, pinch_axis)
    if offset_s:  # the pipeline's own knob (EpisodeConfig.arrival_offset_s)
        episode = {**episode, "arrival_offset_s": offset_s}
    # through from_mapping, as a campaign's TOML is: JSON lists become the config's tuples
    cfg = from_mapping(
        EpisodeConfig,
        {**episode, "object_name": obj, "controller": controller, "controller_overrides": over},
    )
    r = run_episode(cfg, seed, observer=probe)
    first = min(probe.first.values()) if probe.first else None
    return {
        "object": obj, "seed": seed, "success": r.success, "reason": r.reason,
        "restitution": r.extra["contact"]["materials"]["foot"]["restitution"],
        "tilt_deg": probe.tilt, "dx_first_m": None if first is None else first[1],
        # the first-touching foot's centre relative to the box's, and the box's velocity, in C
        "foot_rel_first_C_m": None if first is None else first[2],
        "box_v_first_C_m_s": None if first is None else first[3],
        "mean_power_mech_w": r.mean_power_mech_w,
        "mean_power_elec_w": r.mean_power_elec_w,
        "half_width_at_close_m": None if probe.at_close is None else probe.at_close[0],
        "true_half_width_at_close_m": None if probe.at_close is None else probe.at_close[1],
        # the squeeze's start after the predicted arrival and after the close [s]
        "squeeze_after_arrival_s": None if probe.squeeze is None else probe.squeeze[0],
        "squeeze_after_close_s": None if probe.squeeze is None else probe.squeeze[1],
        "touch_after_arrival_s": probe.touch,
    }  # fmt: skip


def _by(rows: list[dict[str, Any]], key: str, edges: list[float], scale: float = 1.0) -> str:
    out = []
    for lo, hi in itertools.pairwise(edges):
        sel = [r for r in rows if r[key] is not None and lo <= scale * r[key] < hi]
        if sel:
            out.append(f"[{lo:g}, {hi:g}) {sum(r['success'] for r in sel)}/{len(sel)}")
    return "; ".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--controller", default="squeeze")
    ap.add_argument("--overrides", default="{}", help="controller fields as JSON")
    ap.add_argument(
        "--width", choices=("now", "lagged", "measured"), default=None,
        help="the true width now / 0.1 s ago, or the pipeline's measured one (the default)",
    )  # fmt: skip
    ap.add_argument(
        "--pinch-axis", choices=("yaw", "full"), default=None,
        help="upper bound, simulator truth: until the close the feet pinch along the box axis "
        "nearest C's y (yaw: its horizontal part; full: with its roll) instead of along y",
    )  # fmt: skip
    ap.add_argument("--episode", default="{}", help="EpisodeConfig fields as JSON")
    ap.add_argument(
        "--arrival-offset-ms", type=float, default=0.0,
        help="hand the controller every predicted arrival time this much late (< 0: early)",
    )  # fmt: skip
    ap.add_argument("--throws", type=int, default=20)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--objects", default="A,B,C")
    ap.add_argument(
        "--independent-objects", action="store_true",
        help="give each object its own throws (campaign indices k·n … (k+1)·n − 1 for the k-th "
        "object) instead of the same n throws for every object: 3n independent throws (the same "
        "throw index shares its contact draw, orientation and spin across objects otherwise)",
    )  # fmt: skip
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    objects = [o.strip() for o in args.objects.split(",") if o.strip()]
    if any(o not in TRAINING_OBJECTS for o in objects):
        print("strategy_probe: training objects A-C only (D is the test object)", file=sys.stderr)
        return 2
    over = json.loads(args.overrides)
    episode, off = json.loads(args.episode), 1e-3 * args.arrival_offset_ms
    n = args.throws
    seeds = throw_seeds(args.seed, n * len(objects))
    per_object = {
        o: seeds[k * n : (k + 1) * n] if args.independent_objects else seeds[:n]
        for k, o in enumerate(objects)
    }
    jobs = [(o, s, args.controller, over, args.width, episode, off, args.pinch_axis)
            for o in objects for s in per_object[o]]  # fmt: skip
    with mp.get_context("fork").Pool(args.workers) as pool:
        rows = pool.map(_run, jobs)
    if args.json:
        print(json.dumps(rows))
        return 0
    k = sum(r["success"] for r in rows)
    per = {o: sum(r["success"] for r in rows if r["object"] == o) for o in objects}
    mix = Counter(r["reason"] for r in rows if not r["success"])
    power = [r["mean_power_mech_w"] for r in rows if r["success"] and r["mean_power_mech_w"]]
    p_mean = float(np.mean(power)) if power else float("nan")
    elec = [r["mean_power_elec_w"] for r in rows if r["success"] and r["mean_power_elec_w"]]
    e_mean = float(np.mean(elec)) if elec else float("nan")
    print(f"{args.controller} {json.dumps(over)} width={args.width}: {k}/{len(rows)} {per}; "
          f"failures {dict(mix)}; mean power over catches {p_mean:.1f} W mech., "
          f"{e_mean:.0f} W elec.")  # fmt: skip
    print("  by restitution: " + _by(rows, "restitution", [0.2, 0.3, 0.4, 0.5, 0.61]))
    print(
        "  by face tilt at first contact [deg]: " + _by(rows, "tilt_deg", [0, 10, 20, 30, 40, 50])
    )
    print("  by box centre − foot along x at first contact [cm]: "
          + _by(rows, "dx_first_m", [-10, -2, -1, 0, 1, 2, 10], 100.0))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
