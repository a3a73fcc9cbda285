"""The hold: once the object is held the lateral squeeze relaxes to a holding force — enough
friction to carry it (2 μ F ≫ m g), a fraction of the torque-limited squeeze that stopped it,
whose winding losses (∝ τ²) dominate the electrical power."""

from __future__ import annotations

from quadcatch.catching.controller.target import TargetState
from quadcatch.catching.controller_config import CatchControllerConfig


class HoldRelax:
    """The bound on each foot's lateral force after the catch: from ``hold_relax_after_s``
    after the predicted arrival, falling linearly over ``hold_relax_ramp_s`` from
    ``squeeze_force_cap_n`` to ``hold_squeeze_n``.

    Args:
        cfg: ``hold_squeeze_n`` (not ``None``) and the fields above.
    """

    def __init__(self, cfg: CatchControllerConfig) -> None:
        if cfg.hold_squeeze_n is None:
            raise ValueError("HoldRelax needs cfg.hold_squeeze_n (None means no relaxation)")
        self.cfg = cfg
        self.hold_n: float = cfg.hold_squeeze_n

    def bound_n(self, target: TargetState, t_s: float) -> float | None:
        """The lateral force bound at ``t_s`` [N]; ``None`` while the squeeze is unbounded
        (open, staged and waiting, or before the relaxation starts)."""
        if not target.closed or target.waiting or target.t_catch is None:
            return None
        tau = t_s - target.t_catch - self.cfg.hold_relax_after_s
        if tau < 0.0:
            return None
        s = min(tau / self.cfg.hold_relax_ramp_s, 1.0)
        cap = self.cfg.squeeze_force_cap_n
        return cap + (self.hold_n - cap) * s
