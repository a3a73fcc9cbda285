"""One throw's catch, millisecond by millisecond around the arrival: where the box and the feet
are, how fast the box moves and turns, when the feet close, which contacts push how hard — the
mechanism behind one outcome, for objects A–C.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/catch_timeline.py --object B --seed 4242 \\
        [--campaign-index 3] [--overrides '{"match_fall_s": 0.03}'] [--every-ms 2] \\
        [--from-ms -40] [--to-ms 60] [--config FILE.toml]

``--campaign-index i`` takes the seed of throw i of a campaign with ``--seed`` (what
``quadcatch campaign --seed S`` throws); without it ``--seed`` is the throw's own seed. Columns:
time from the box centre's true arrival at the catch plane [ms]; ``cl`` closed; ``box`` its
centre in C [cm]; ``v`` its velocity [m/s]; ``|w|`` its spin [rad/s]; ``tilt`` the angle
between C's y and its nearest face normal [deg]; ``fL-b`` / ``fR-b`` each front foot minus the
box centre [cm]; then each contact's normal force [N] by robot geom. Ends with the outcome.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from quadcatch.config import from_mapping, load_toml
from quadcatch.conventions import TRAINING_OBJECTS
from quadcatch.experiments.campaign import throw_seed
from quadcatch.sim.thrower import pinch_face_angles_deg


class Timeline:
    """Tick observer: the box, the feet and the contacts of every tick after the release."""

    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        import mujoco

        from quadcatch.robot.go1_constants import foot_site
        from quadcatch.sim.objects import OBJECT_GEOM, OBJECT_JOINT

        m = world.model
        self.thrower, self.rows = thrower, []
        self.geom = m.geom(OBJECT_GEOM).id
        j = m.joint(OBJECT_JOINT)
        self.qa, self.va = int(j.qposadr[0]), int(j.dofadr[0])
        self.sites = {leg: m.site(foot_site(leg)).id for leg in ("FL", "FR")}
        self.T_C_world = np.linalg.inv(world.T_world_C)
        self._f6 = np.zeros(6)
        self._mj = mujoco

    def on_tick(self, world: Any, pipeline: Any) -> None:
        if not self.thrower.released:
            return
        m, d = world.model, world.data
        R_Cw, p_Cw = self.T_C_world[:3, :3], self.T_C_world[:3, 3]
        box = R_Cw @ d.qpos[self.qa : self.qa + 3] + p_Cw
        v = R_Cw @ d.qvel[self.va : self.va + 3]
        Rb = R_Cw @ d.geom_xmat[self.geom].reshape(3, 3)
        w = Rb @ d.qvel[self.va + 3 : self.va + 6]
        tilt = float(pinch_face_angles_deg(Rb))  # pinch line to the nearest face
        feet = {leg: R_Cw @ d.site_xpos[s] + p_Cw for leg, s in self.sites.items()}
        forces = {}
        for i in range(d.ncon):
            c = d.contact[i]
            if self.geom not in (c.geom1, c.geom2):
                continue
            other = c.geom2 if c.geom1 == self.geom else c.geom1
            self._mj.mj_contactForce(m, d, i, self._f6)
            name = m.geom(other).name.replace("_geom", "")
            forces[name] = forces.get(name, 0.0) + float(self._f6[0])
        closed = pipeline.controller.closed
        self.rows.append((float(d.time), closed, box, v, float(np.linalg.norm(w)), tilt, feet,
                          forces))  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--object", default="B")
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--campaign-index", type=int, default=None)
    ap.add_argument("--controller", default=None)
    ap.add_argument("--overrides", default="{}", help="controller fields as JSON")
    ap.add_argument("--config", default=None, help="a campaign TOML whose [episode] to use")
    ap.add_argument("--every-ms", type=float, default=2.0)
    ap.add_argument("--from-ms", type=float, default=-40.0)
    ap.add_argument("--to-ms", type=float, default=60.0)
    args = ap.parse_args()
    if args.object not in TRAINING_OBJECTS:
        print("catch_timeline: training objects A-C only (D is the test object)", file=sys.stderr)
        return 2
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    episode: dict[str, Any] = dict(load_toml(args.config).get("episode", {})) if args.config else {}
    episode["object_name"] = args.object
    if args.controller:
        episode["controller"] = args.controller
    over = {**episode.get("controller_overrides", {}), **json.loads(args.overrides)}
    if over:
        episode["controller_overrides"] = over
    cfg = from_mapping(EpisodeConfig, episode)
    seed = args.seed if args.campaign_index is None else throw_seed(args.seed, args.campaign_index)
    tl = Timeline()
    r = run_episode(cfg, seed, observer=tl)
    t_arr = r.t_arrival_s or 0.0
    step = max(1, round(args.every_ms))
    print(f"{args.object} seed {seed} success={r.success} reason={r.reason} "
          f"t_close-t_arrival={1e3 * ((r.t_close_s or np.nan) - t_arr):+.1f} ms "
          f"contact={json.dumps(r.extra['contact']['materials']['foot'])}")  # fmt: skip
    for k, (t, closed, box, v, w, tilt, feet, forces) in enumerate(tl.rows):
        ms = 1e3 * (t - t_arr)
        if not (args.from_ms <= ms <= args.to_ms) or k % step:
            continue
        fl, fr = (100 * (feet[leg] - box) for leg in ("FL", "FR"))
        f = " ".join(f"{n}:{v_:.0f}N" for n, v_ in sorted(forces.items()) if v_ > 0.5)
        print(f"{ms:+7.1f} cl={int(closed)} box=({100 * box[0]:+5.1f},{100 * box[1]:+5.1f},"
              f"{100 * box[2]:+5.1f}) v=({v[0]:+5.2f},{v[1]:+5.2f},{v[2]:+5.2f}) |w|={w:5.1f} "
              f"tilt={tilt:4.1f} fL-b=({fl[0]:+5.1f},{fl[1]:+5.1f},{fl[2]:+5.1f}) "
              f"fR-b=({fr[0]:+5.1f},{fr[1]:+5.1f},{fr[2]:+5.1f}) {f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
