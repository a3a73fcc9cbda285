"""MuJoCo's interactive viewer for the simulating commands (``--viewer``).

:func:`require_display` says in one line, before any work, that there is no display.
:class:`Pacer` paces a loop to simulated time (the part that is tested without a display), and
:class:`PassiveViewer` opens :func:`mujoco.viewer.launch_passive` on a world and syncs it about
60 times a second of simulated time, each sync waiting until the wall clock has caught up: one
second simulated takes about one second watched (slower when the simulation itself is slower
than real time). It is both an ``on_tick(world)`` callback (``sim hold``, ``sim throw``,
``standup``) and an episode observer (``catch``, ``demo``: ``on_start``, ``on_tick``,
``standup_tick``). Closing the window lets the run finish unpaced.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

from quadcatch.errors import InputError

#: viewer syncs per second of simulated time
VIEWER_FPS = 60.0


def add_viewer_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--viewer``: watch the run in MuJoCo's interactive viewer (needs a display)."""
    parser.add_argument(
        "--viewer",
        action="store_true",
        help="watch it in MuJoCo's interactive viewer, paced to simulated time (needs a display)",
    )


def require_display(option: str) -> None:
    """Raise :class:`InputError` (exit 2) unless a display (X11 or Wayland) is available."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError(
            f"{option} needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; run it on "
            "a desktop (or over ssh -X), or write a video with --video FILE instead"
        )


class Pacer:
    """Paces a loop to simulated time.

    :meth:`due` says whether a sync is due at simulated time ``t`` (at most ``fps`` a simulated
    second); :meth:`wait` then sleeps until the wall clock has advanced as far as the simulated
    time has since the first call. When the simulation falls more than ``max_behind_s`` behind
    the wall clock (a slow stretch), or time goes backwards (a reset), the pacing restarts from
    there instead of racing to catch up.
    """

    def __init__(
        self,
        fps: float = VIEWER_FPS,
        *,
        max_behind_s: float = 0.1,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.period_s = 1.0 / fps
        self.max_behind_s = float(max_behind_s)
        self._clock = clock
        self._sleep = sleep
        self._t0: float | None = None  # simulated time at the anchor
        self._wall0 = 0.0
        self._next = 0.0
        self._last = 0.0
        self.slept_s = 0.0

    def _anchor(self, t_sim: float) -> None:
        self._t0, self._wall0 = t_sim, self._clock()
        self._next = t_sim

    def due(self, t_sim: float) -> bool:
        """Whether a sync is due at simulated time ``t_sim`` [s] (advances the schedule)."""
        if self._t0 is None or t_sim + 1e-9 < self._last:
            self._anchor(t_sim)  # the first call, or time went backwards (a reset)
        self._last = t_sim
        if t_sim + 1e-9 < self._next:
            return False
        self._next += self.period_s
        if self._next <= t_sim:  # a jump ahead: the next sync one period from now
            self._next = t_sim + self.period_s
        return True

    def wait(self, t_sim: float) -> float:
        """Sleep until the wall clock has caught up with ``t_sim``; returns the seconds slept."""
        if self._t0 is None:
            self._anchor(t_sim)
        assert self._t0 is not None
        ahead = (t_sim - self._t0) - (self._clock() - self._wall0)
        if ahead > 0:
            self._sleep(ahead)
            self.slept_s += ahead
            return ahead
        if -ahead > self.max_behind_s:  # the simulation is slower: pace from here on
            self._t0, self._wall0 = t_sim, self._clock()
        return 0.0


class PassiveViewer:
    """MuJoCo's passive viewer on the world it is called with, paced by a :class:`Pacer`.

    Args:
        pacer: the pacing (default: 60 syncs a simulated second, real time).
        launch: ``launch(model, data)`` → a viewer handle (default
            :func:`mujoco.viewer.launch_passive`; tests give a stand-in).
    """

    def __init__(self, pacer: Pacer | None = None, launch: Callable[..., Any] | None = None):
        self.pacer = pacer if pacer is not None else Pacer()
        self._launch = launch
        self._handle: Any = None
        self._model: Any = None
        self.syncs = 0

    def _open(self, world: Any) -> Any:
        if self._handle is not None and self._model is world.model:
            return self._handle
        self.close()
        launch = self._launch
        if launch is None:
            import mujoco.viewer

            launch = mujoco.viewer.launch_passive
        self._handle = launch(world.model, world.data)
        self._model = world.model
        return self._handle

    def __call__(self, world: Any) -> None:
        handle = self._open(world)
        t = float(world.t_s)
        if not self.pacer.due(t):
            return
        if hasattr(handle, "is_running") and not handle.is_running():
            return  # the window was closed: let the run finish
        handle.sync()
        self.syncs += 1
        self.pacer.wait(t)

    # the episode observer's hooks
    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        self(world)

    def on_tick(self, world: Any, pipeline: Any) -> None:
        self(world)

    def standup_tick(self, world: Any) -> None:
        self(world)

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None
            self._model = None


def open_viewer(args: argparse.Namespace, *, option: str = "--viewer") -> PassiveViewer | None:
    """A :class:`PassiveViewer` when ``args.viewer`` is set (after :func:`require_display`),
    else None. Call it before any work, so that a missing display is the first thing said."""
    if not getattr(args, "viewer", False):
        return None
    require_display(option)
    return PassiveViewer()


def each_tick(*callbacks: Callable[[Any], None] | None) -> Callable[[Any], None] | None:
    """One ``on_tick(world)`` for the video recorder and the viewer of a command, either or both
    (``None`` entries are left out): ``None`` for none, the callback itself for one."""
    live = [cb for cb in callbacks if cb is not None]
    if len(live) <= 1:
        return live[0] if live else None

    def tick(world: Any) -> None:
        for cb in live:
            cb(world)

    return tick
