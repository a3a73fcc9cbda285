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

    def touching(self, data: mujoco.MjData) -> tuple[bool, bool, bool, bool, float]:
        """(left front calf/foot, right front calf/foot, floor, other robot part, deepest
        penetration of the object into the robot [m])."""
        n = data.ncon
        if n == 0:
            return False, False, False, False, 0.0
        con = data.contact
        g = con.geom[:n]
        if self.obj not in g.ravel().tolist():  # the common case: only the robot's own contacts
            return False, False, False, False, 0.0
        # the object's contacts (an object touching itself has none): category of the partner
        rows, cols = np.nonzero(g == self.obj)
        cat = self.cat[g[rows, 1 - cols]]
        robot = cat != self.FLOOR
        depth = float(-con.dist[:n][rows][robot].min()) if robot.any() else 0.0
        cats = cat.tolist()
        return (
            self.LEFT in cats,
            self.RIGHT in cats,
            self.FLOOR in cats,
            self.ROBOT in cats,
            max(depth, 0.0),
        )
