"""The object's contacts each tick, by category: the left and the right front calf/foot, the
floor, any other robot part — what the episode's success rule and its trace read."""

from __future__ import annotations

import mujoco
import numpy as np

from quadcatch.robot.go1_constants import LEGS, TRUNK_BODY, body_name
from quadcatch.robot.go1_model import FLOOR_GEOM
from quadcatch.sim.objects import OBJECT_GEOM


class ObjectContacts:
    """Classifies the object's contacts each tick: left / right front calf+foot, floor, any
    other robot part (trunk, thighs, hips, rear legs)."""

    OTHER, LEFT, RIGHT, FLOOR, ROBOT = 0, 1, 2, 3, 4

    def __init__(self, model: mujoco.MjModel) -> None:
        self.obj = int(model.geom(OBJECT_GEOM).id)
        cat = np.zeros(model.ngeom, dtype=np.int8)
        robot_bodies = {int(model.body(TRUNK_BODY).id)}
        for leg in LEGS:
            for kind in ("hip", "thigh", "calf"):
                robot_bodies.add(int(model.body(body_name(leg, kind)).id))
        left = int(model.body(body_name("FL", "calf")).id)
        right = int(model.body(body_name("FR", "calf")).id)
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            if b == left:
                cat[g] = self.LEFT
            elif b == right:
                cat[g] = self.RIGHT
            elif b in robot_bodies:
                cat[g] = self.ROBOT
        cat[int(model.geom(FLOOR_GEOM).id)] = self.FLOOR
        self.cat = cat
        self.cat_list: list[int] = cat.tolist()

    def touching(self, data: mujoco.MjData) -> tuple[bool, bool, bool, bool, float]:
        """(left front calf/foot, right front calf/foot, floor, other robot part, deepest
        penetration of the object into the robot [m])."""
        n = data.ncon
        if n == 0:
            return False, False, False, False, 0.0
        con = data.contact
        flat = con.geom[:n].ravel().tolist()
        obj = self.obj
        if obj not in flat:  # the common case: only the robot's own contacts
            return False, False, False, False, 0.0
        # the object's contacts (an object touching itself has none), joint by joint in floats
        # (a dozen numpy calls on a few contacts cost more): the category of the partner, the
        # deepest penetration into anything but the floor
        cat, dist = self.cat_list, con.dist[:n].tolist()
        seen = [False] * 5
        deepest: float | None = None
        for i in range(n):
            a, b = flat[2 * i], flat[2 * i + 1]
            if a == obj:
                c = cat[b]
            elif b == obj:
                c = cat[a]
            else:
                continue
            seen[c] = True
            if c != self.FLOOR:
                d = -dist[i]
                if deepest is None or d > deepest:
                    deepest = d
        depth = 0.0 if deepest is None else deepest
        return (
            seen[self.LEFT],
            seen[self.RIGHT],
            seen[self.FLOOR],
            seen[self.ROBOT],
            max(depth, 0.0),
        )
