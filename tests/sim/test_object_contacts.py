"""The episode's per-tick contact classification (ObjectContacts.touching) on hand-made contact
lists: the robot's own contacts only, and the object against each category."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from quadcatch.robot.go1_constants import body_name
from quadcatch.robot.go1_model import FLOOR_GEOM
from quadcatch.sim.episode import EpisodeConfig, get_world
from quadcatch.sim.object_contacts import ObjectContacts


def _data(pairs: list[tuple[int, int]], dists: list[float]) -> SimpleNamespace:
    return SimpleNamespace(
        ncon=len(pairs),
        contact=SimpleNamespace(geom=np.array(pairs, dtype=np.int32).reshape(-1, 2),
                                dist=np.array(dists, dtype=float)),
    )  # fmt: skip


def test_touching_classifies_the_objects_partners() -> None:
    m = get_world(EpisodeConfig(method="min-distance", object_name="B")).model
    oc = ObjectContacts(m)
    floor = int(m.geom(FLOOR_GEOM).id)

    def geom_of(body: str) -> int:
        b = int(m.body(body).id)
        return int(np.flatnonzero(m.geom_bodyid == b)[0])

    left, right = geom_of(body_name("FL", "calf")), geom_of(body_name("FR", "calf"))
    trunk_thigh = geom_of(body_name("RL", "thigh"))
    obj = oc.obj
    assert oc.touching(_data([], [])) == (False, False, False, False, 0.0)
    # the robot on the floor only: no object involved
    assert oc.touching(_data([(floor, left), (right, floor)], [-0.001, -0.002])) == (
        False, False, False, False, 0.0,
    )  # fmt: skip
    got = oc.touching(
        _data(
            [(floor, left), (obj, left), (right, obj), (obj, floor)], [-0.1, -0.003, -0.004, -0.5]
        )
    )
    assert got == (True, True, True, False, 0.004)  # deepest into the robot, not the floor
    got = oc.touching(_data([(trunk_thigh, obj)], [0.001]))
    assert got == (False, False, False, True, 0.0)  # separated (positive distance): no depth
