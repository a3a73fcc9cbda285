"""The simulator's side of a Rerun recording (``quadcatch catch --rerun``, ``demo --rerun``,
``run --camera sim --rerun``), and a group of episode observers.

:class:`EpisodeRecording` is a :class:`~quadcatch.sim.episode.TickObserver` around a
:class:`~quadcatch.catching.recording.PipelineRecording` (what the pipeline measured, predicted,
chose and commanded) that adds what only the simulator knows, at every 1 kHz tick:

``world/object/position``, ``world/object/true_path``
    the object's true centre in C from its release (per tick), and its whole path as a line
    (at the end);
``world/robot/feet/true``
    the front feet's true positions (FR, FL) in C;
``world/contacts``
    where the object touches anything (the feet, the rest of the robot, the floor), per tick.

With ``start="standup"`` the stand-up is recorded too (feet only: the pipeline starts after
it; positions are in the keyframe's C until the episode moves C to where the robot knelt).

:class:`ObserverGroup` hands every call to several observers (a video, a recording, a viewer).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.catching.pipeline import CatchPipeline
from quadcatch.catching.recording import PipelineRecording
from quadcatch.robot.go1_constants import FRONT_LEGS, foot_geom
from quadcatch.sim.episode import TickObserver
from quadcatch.sim.object_contacts import ObjectContacts
from quadcatch.sim.thrower import Thrower
from quadcatch.sim.world import World

FEET_TRUE = "world/robot/feet/true"
OBJECT_POSITION = "world/object/position"
CONTACTS = "world/contacts"
_NONE = np.zeros((0, 3))


class EpisodeRecording(TickObserver):
    """Records an episode into ``path`` (``.rrd``; see the module docstring)."""

    def __init__(self, path: str | Path, *, name: str = "quadcatch episode") -> None:
        self.recording = PipelineRecording(path, name=name)
        rec = self.recording
        rec.style(FEET_TRUE, (60, 120, 255), 0.014)
        rec.style(OBJECT_POSITION, (255, 255, 255), 0.02)
        rec.style(CONTACTS, (255, 0, 255), 0.01)
        self._world: World | None = None
        self._thrower: Thrower | None = None
        self._true: list[np.ndarray] = []

    def _bind(self, world: World) -> None:
        if self._world is world:
            return
        self._world = world
        self._feet = [int(world.model.geom(foot_geom(leg)).id) for leg in FRONT_LEGS]
        self._contacts = ObjectContacts(world.model)

    def _feet_C(self, world: World) -> np.ndarray:
        T = world.catch_frame.T_C_world
        P = np.asarray(world.data.geom_xpos[self._feet], float)
        return np.asarray(P @ T[:3, :3].T + T[:3, 3])

    def standup_tick(self, world: World) -> None:
        if self._world is None:
            self.recording.event(float(world.t_s), "stand-up onto the rear legs")
        self._bind(world)
        self.recording.points_only(float(world.t_s), {FEET_TRUE: self._feet_C(world)})

    def on_start(self, world: World, pipeline: CatchPipeline, thrower: Thrower) -> None:
        self._bind(world)
        self._thrower = thrower
        self.recording.attach(pipeline)
        self.recording.event(float(world.t_s), "the throw starts (the thrower's hand moves)")

    def on_tick(self, world: World, pipeline: CatchPipeline) -> None:
        t = float(world.t_s)
        obj = _NONE
        if self._thrower is not None and self._thrower.released:
            p = np.array(self._thrower.object_C(world.data), dtype=float)
            self._true.append(p)
            obj = p[None, :]
        self.recording.on_tick(
            t,
            pipeline,
            {
                FEET_TRUE: self._feet_C(world),
                OBJECT_POSITION: obj,
                CONTACTS: self._contact_points(world),
            },
        )

    def _contact_points(self, world: World) -> np.ndarray:
        d = world.data
        n = int(d.ncon)
        if n == 0:
            return _NONE
        g = d.contact.geom[:n]
        obj = self._contacts.obj
        hit = (g[:, 0] == obj) | (g[:, 1] == obj)
        if not hit.any():
            return _NONE
        T = world.catch_frame.T_C_world
        P = np.asarray(d.contact.pos[:n][hit], float)
        return np.asarray(P @ T[:3, :3].T + T[:3, 3])

    def close(self, result: dict[str, Any] | None = None) -> None:
        """Write the true path and the result, and finish the file."""
        rec = self.recording
        if len(self._true) >= 2:
            rr = rec.rr
            rec.log(
                "world/object/true_path",
                rr.LineStrips3D([np.array(self._true)], radii=0.003, colors=[(220, 220, 220)]),
                static=True,
            )
        rec.close(result)


def group_observers(observers: list[TickObserver]) -> TickObserver | None:
    """None, the one observer, or an :class:`ObserverGroup` of them."""
    if len(observers) <= 1:
        return observers[0] if observers else None
    return ObserverGroup(*observers)


class ObserverGroup(TickObserver):
    """Hands each observer call (and the stand-up's ``standup_tick``) to every member."""

    def __init__(self, *members: TickObserver) -> None:
        self.members = [m for m in members if m is not None]

    def on_start(self, world: World, pipeline: CatchPipeline, thrower: Thrower) -> None:
        for m in self.members:
            m.on_start(world, pipeline, thrower)

    def on_tick(self, world: World, pipeline: CatchPipeline) -> None:
        for m in self.members:
            m.on_tick(world, pipeline)

    def standup_tick(self, world: World) -> None:
        for m in self.members:
            if hasattr(m, "standup_tick"):
                m.standup_tick(world)
