"""The rig: what the catching pipeline needs to know about the robot it runs on.

Three things: the catch frame C (from the kneeling trunk pose), the closed-feet workspace in C,
and the kneeling hold (joint PD towards the kneel keyframe plus the feed-forward torques that
hold it). The simulator's :class:`~quadcatch.sim.world.World` is a rig; so is :class:`ModelRig`,
the same numbers read from a shipped artefact (``assets/go1_kneel_rig.json``) that the
simulator writes from a settled kneel (``python -m quadcatch.sim.rig_artifact``; a test checks
that the file equals the world's values). A real Go1 takes its rig from that artefact, so the
hardware path never imports the simulator.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from quadcatch.errors import DataError
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.workspace import CatchFrame, Workspace

#: The shipped rig of the Go1 model (written by ``python -m quadcatch.sim.rig_artifact``).
RIG_PATH: Path = Path(__file__).with_name("assets") / "go1_kneel_rig.json"
RIG_FORMAT = "quadcatch-rig"
RIG_VERSION = 1

_HOLD_FIELDS = ("q_des_rad", "dq_des_rad_s", "kp_nm_rad", "kd_nms_rad", "tau_ff_nm")


class Rig(Protocol):
    """What :func:`quadcatch.catching.assembly.build_pipeline` reads from the robot's side."""

    @property
    def workspace(self) -> Workspace: ...

    @property
    def T_world_C(self) -> np.ndarray: ...

    def kneel_hold_command(self, state: RobotState | None = None) -> JointCommand: ...


class ModelRig:
    """A rig from stored numbers: the catch frame, the kneeling hold and the settled joints.

    Args:
        catch_frame: C and the kneeling trunk pose it was built from.
        hold: the kneeling hold command.
        settled_q_rad: the joint angles the hold settles to (12,) [rad].
    """

    def __init__(
        self, catch_frame: CatchFrame, hold: JointCommand, settled_q_rad: npt.ArrayLike
    ) -> None:
        self.catch_frame = catch_frame
        self.workspace = Workspace(catch_frame)
        self.T_world_C = np.array(catch_frame.T_world_C, dtype=float)
        self._hold = hold
        self.settled_q_rad = np.array(settled_q_rad, dtype=float)

    @property
    def T_C_trunk0(self) -> np.ndarray:
        """The trunk's pose in C in the kneeling pose (the controller's reference at reset)."""
        return np.asarray(self.catch_frame.T_C_trunk, dtype=float)

    def kneel_hold_command(self, state: RobotState | None = None) -> JointCommand:
        """The kneeling hold (constant: the motors close the loop)."""
        return self._hold

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form (floats round-trip exactly through ``json``)."""
        return {
            "format": RIG_FORMAT,
            "version": RIG_VERSION,
            "T_world_C": self.catch_frame.T_world_C.tolist(),
            "T_world_trunk": self.catch_frame.T_world_trunk.tolist(),
            "kneel_hold": {k: getattr(self._hold, k).tolist() for k in _HOLD_FIELDS},
            "settled_q_rad": self.settled_q_rad.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "rig") -> ModelRig:
        """The rig of :meth:`to_dict`.

        Raises:
            DataError: another format or version, a missing field or a wrong shape.
        """
        if d.get("format") != RIG_FORMAT or d.get("version") != RIG_VERSION:
            raise DataError(
                f"not a {RIG_FORMAT} v{RIG_VERSION} file (format {d.get('format')!r}, version "
                f"{d.get('version')!r}); regenerate it with `python -m quadcatch.sim.rig_artifact`",
                path=source,
            )
        try:
            frame = CatchFrame(_array(d, "T_world_C", (4, 4)), _array(d, "T_world_trunk", (4, 4)))
            hold = d["kneel_hold"]
            cmd = JointCommand(*(_array(hold, k, (12,)) for k in _HOLD_FIELDS))
            return cls(frame, cmd, _array(d, "settled_q_rad", (12,)))
        except (KeyError, TypeError, ValueError) as exc:
            raise DataError(f"malformed rig file: {exc}", path=source) from exc


def _array(d: dict[str, Any], key: str, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(d[key], dtype=float)
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise ValueError(f"{key} must be finite with shape {shape}, got shape {a.shape}")
    return a


def load_rig(path: str | Path = RIG_PATH) -> ModelRig:
    """The rig stored at ``path`` (default: the shipped Go1 rig).

    Raises:
        DataError: unreadable or malformed file.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise DataError(f"cannot read the rig file: {exc}", path=str(p)) from exc
    if not isinstance(data, dict):
        raise DataError("a rig file holds one JSON object", path=str(p))
    return ModelRig.from_dict(data, source=str(p))
