"""When the feet close: the paper's threshold on the time remaining, or the time-to-contact
rule that is the same for every object width (seed paper Sec. III-D2 for the first)."""

from __future__ import annotations

from quadcatch.catching.controller.gaps import GapSchedule
from quadcatch.catching.controller.target import TargetState
from quadcatch.catching.controller_config import CatchControllerConfig


class ClosingRule:
    """The closing decision, evaluated on every tick with the latest target.

    * the paper's: ``t_catch − t < t_thresh``;
    * with ``contact_lead_s`` and a measured width: ``t + time_to_contact ≥ t_catch + lead``,
      ``time_to_contact = close_dead_time + (open gap − contact gap) / close_speed`` (the legs'
      identified closing response).

    Either fires ``delay_compensation_s`` earlier on a robot identified as slower than tuned.

    Args:
        cfg: the thresholds above.
        gaps: the feet's gap schedule (the open and contact gaps of the time to contact).
    """

    def __init__(self, cfg: CatchControllerConfig, gaps: GapSchedule) -> None:
        self.cfg = cfg
        self.gaps = gaps

    def time_to_contact_s(self, target: TargetState) -> float | None:
        """Predicted time from a close command to the feet touching the object's faces [s]
        (``None`` without a measured width)."""
        contact = self.gaps.contact_gap_m(target)
        if contact is None:
            return None
        travel = max(0.0, self.gaps.open_gap_m(target) - contact)
        return self.cfg.close_dead_time_s + travel / self.cfg.close_speed_m_s

    def holds(self, target: TargetState, t_s: float) -> bool:
        """Whether the rule holds at ``t_s`` [s] (``False`` without a predicted catch time)."""
        if target.t_catch is None:
            return False
        lead = self.cfg.contact_lead_s
        ttc = self.time_to_contact_s(target) if lead is not None else None
        comp = self.cfg.delay_compensation_s
        if lead is None or ttc is None:
            return target.t_catch - t_s < self.cfg.t_thresh_s + comp
        return t_s + ttc + comp >= target.t_catch + lead
