"""The catch controller's optional behaviours as parts of its core, made from a
:class:`CatchControllerConfig` (a part is ``None`` when its option is off: nothing runs)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadcatch.catching.controller.centre import ApproachGlide, ClosedCentre, FallMatch
from quadcatch.catching.controller.closing import ClosingRule
from quadcatch.catching.controller.gaps import GapSchedule
from quadcatch.catching.controller.hold import HoldRelax
from quadcatch.catching.controller.staged import StagedClose
from quadcatch.catching.controller_config import CatchControllerConfig


def closed_gains(cfg: CatchControllerConfig) -> tuple[float | np.ndarray, float | np.ndarray]:
    """(K_p, K_d) once closed: per axis (``kp_closed_n_m``, ``kd_closed_n_s_m``) or the open
    ones (scalars) [N/m], [N s/m]."""
    kp = float(cfg.kp_n_m) if cfg.kp_closed_n_m is None else np.asarray(cfg.kp_closed_n_m, float)
    kd: float | np.ndarray = (
        float(cfg.kd_n_s_m)
        if cfg.kd_closed_n_s_m is None
        else np.asarray(cfg.kd_closed_n_s_m, dtype=float)
    )
    return kp, kd


@dataclass(frozen=True)
class ControllerParts:
    """What the core asks each tick: the feet's gap, when to close, where the centre goes,
    and the optional stage, glide, fall and hold.

    Attributes:
        gaps: the feet's half-gap (open, staged, closed).
        closing: the closing rule.
        closed_centre: the closed feet's centre (offset, give-way, hold move).
        approach: the open feet's glide (``None``: they jump to each target, the paper's).
        fall: the centre falling with the object (``None``: off).
        staged: the staged close (``None``: the feet close in one go, the paper's).
        hold_relax: the squeeze relaxed to a holding force (``None``: off).
    """

    gaps: GapSchedule
    closing: ClosingRule
    closed_centre: ClosedCentre
    approach: ApproachGlide | None = None
    fall: FallMatch | None = None
    staged: StagedClose | None = None
    hold_relax: HoldRelax | None = None

    @classmethod
    def from_config(cls, cfg: CatchControllerConfig) -> ControllerParts:
        """The parts ``cfg`` switches on (the paper's configuration: none of the optional)."""
        gaps = GapSchedule(cfg)
        return cls(
            gaps=gaps,
            closing=ClosingRule(cfg, gaps),
            closed_centre=ClosedCentre(cfg),
            approach=None if cfg.approach_speed_m_s is None else ApproachGlide(cfg),
            fall=FallMatch(cfg) if cfg.match_fall_s > 0.0 else None,
            staged=(
                None
                if cfg.stage_clearance_m is None
                else StagedClose(cfg, gaps, closed_gains(cfg)[1])
            ),
            hold_relax=None if cfg.hold_squeeze_n is None else HoldRelax(cfg),
        )
