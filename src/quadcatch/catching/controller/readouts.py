"""What the catch controller reports and what its parts say now, read from its
:class:`TargetState` and :class:`ControllerParts` — the base of
:class:`~quadcatch.catching.controller.core.CatchController` (its law is in the core)."""

from __future__ import annotations

import numpy as np

from quadcatch.catching.controller.parts import ControllerParts
from quadcatch.catching.controller.target import TargetState


class ControllerReadouts:
    """The controller's readable state (the latest target, the close's times) and its parts'
    answers for the current target (gaps, the closing rule, the centre, the fall, the hold)."""

    target: TargetState
    parts: ControllerParts

    @property
    def closed(self) -> bool:
        return self.target.closed

    @property
    def t_close_s(self) -> float | None:
        """When the feet were told to close [s], or ``None``."""
        return self.target.t_close

    @property
    def t_catch_s(self) -> float | None:
        """The latest (or frozen) predicted catch time [s]."""
        return self.target.t_catch

    @property
    def center_C_m(self) -> np.ndarray:
        """The catch point the feet are placed around, after clipping [m, C]."""
        return self.target.center_C.copy()

    @property
    def raw_target_C_m(self) -> np.ndarray | None:
        """The latest target as the selector gave it, before clipping [m, C]."""
        raw = self.target.raw_C
        return None if raw is None else raw.copy()

    @property
    def velocity_C_m_s(self) -> np.ndarray | None:
        """The object's latest predicted velocity at the catch time [m/s, C] (``None``: none)."""
        v = self.target.velocity_C
        return None if v is None else v.copy()

    @property
    def clip_distance_m(self) -> float:
        """How far clipping moved the latest (or frozen) target [m]."""
        return self.target.clip_distance

    @property
    def half_width_m(self) -> float | None:
        """The object's lateral half-extent the controller works with [m] (``None``: unknown)."""
        return self.target.half_width

    @property
    def t_touch_s(self) -> float | None:
        """When the staged close's waiting feet were first touched [s]; ``None`` before."""
        return None if self.parts.staged is None else self.parts.staged.t_touch_s

    @property
    def t_squeeze_s(self) -> float | None:
        """When the squeeze started [s]: the close itself, or with the staged close the first
        contact or the fallback; ``None`` before."""
        return self.target.t_squeeze

    # ------------------------------------------------------------------ the parts, asked
    def open_gap_m(self) -> float:
        """The open feet's lateral half-gap [m] (:meth:`GapSchedule.open_gap_m`)."""
        return self.parts.gaps.open_gap_m(self.target)

    def gap_m(self, t_s: float) -> float:
        """The desired feet's lateral half-gap at ``t_s`` [m] (:meth:`GapSchedule.gap_m`)."""
        return self.parts.gaps.gap_m(self.target, t_s)

    def time_to_contact_s(self) -> float | None:
        """From a close command to the feet at the faces [s] (:class:`ClosingRule`)."""
        return self.parts.closing.time_to_contact_s(self.target)

    def closing_rule(self, t_s: float) -> bool:
        """Whether the closing rule (:class:`ClosingRule`) holds at ``t_s`` with the current
        target, whoever drives the feet (a learning agent shifts it by evaluating it at
        ``t_s + δ``: the rule fires δ earlier)."""
        return self.parts.closing.holds(self.target, t_s)

    def center_desired_C(self, t_s: float) -> np.ndarray:
        """The point the feet are placed around at ``t_s`` [m, C] (:class:`ClosedCentre`)."""
        return self.parts.closed_centre.centre(self.target, t_s)

    def fall_offset(self, t_s: float) -> tuple[float, float]:
        """(vertical offset [m], rate [m/s]) of the centre at ``t_s`` (:class:`FallMatch`)."""
        fall = self.parts.fall
        return (0.0, 0.0) if fall is None else fall.offset(self.target, t_s)

    def hold_force_bound_n(self, t_s: float) -> float | None:
        """The bound on each foot's lateral force at ``t_s`` [N] (:class:`HoldRelax`)."""
        relax = self.parts.hold_relax
        return None if relax is None else relax.bound_n(self.target, t_s)
