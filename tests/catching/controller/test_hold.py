"""The hold's relaxation of the lateral squeeze, in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from quadcatch.catching.controller import CatchControllerConfig, TargetState
from quadcatch.catching.controller.hold import HoldRelax


def test_the_relaxation_needs_a_holding_force():
    with pytest.raises(ValueError, match="hold_squeeze_n"):
        HoldRelax(CatchControllerConfig())


def test_the_bound_falls_linearly_from_the_cap_to_the_holding_force():
    cfg = CatchControllerConfig(
        hold_squeeze_n=20.0,
        hold_relax_after_s=0.05,
        hold_relax_ramp_s=0.1,
        squeeze_force_cap_n=100.0,
    )
    h = HoldRelax(cfg)
    tg = TargetState(center_C=np.zeros(3), gap_at_close=0.15, t_catch=0.5)
    assert h.bound_n(tg, 0.6) is None  # open
    tg.closed = True
    assert h.bound_n(tg, 0.549) is None
    assert h.bound_n(tg, 0.55) == pytest.approx(100.0)
    assert h.bound_n(tg, 0.60) == pytest.approx(60.0)
    assert h.bound_n(tg, 0.65) == pytest.approx(20.0) and h.bound_n(tg, 2.0) == pytest.approx(20.0)
    tg.waiting = True
    assert h.bound_n(tg, 0.6) is None  # the staged feet have not squeezed yet
