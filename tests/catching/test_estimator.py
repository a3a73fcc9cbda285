"""The frame-rate half of the pipeline (catching/estimator.py) and its one builder: the trigger's
confirming pairs and the points they feed, the predictor's store, the GMM loaded from the
settings, and the same targets from the same measurements however it was built."""

from __future__ import annotations

import numpy as np
import pytest

from quadcatch.catching.estimator import CatchEstimator, FrameOutcome, build_estimator
from quadcatch.catching.pipeline import PipelineConfig
from quadcatch.catching.reach_gmm import load_gmm
from quadcatch.conventions import GRAVITY_M_S2
from quadcatch.errors import ArtifactError
from quadcatch.perception.measurement import Measurement

CENTER = (0.22, 0.0, -0.07)
P0, V0, T_RELEASE = np.array([2.0, 0.05, 0.45]), np.array([-4.0, -0.1, 1.0]), 0.2


def _measurements(n: int = 14) -> list[Measurement]:
    """At rest in the hand for 4 frames, then a noiseless parabola, at 30 fps."""
    out = []
    for k in range(n):
        t = k / 30.0
        tau = max(0.0, t - T_RELEASE)
        p = P0 + V0 * tau + np.array([0.0, 0.0, -0.5 * GRAVITY_M_S2 * tau * tau])
        out.append(Measurement(t, t, p_C_m=p, source="test"))
    return out


def _run(est: CatchEstimator) -> list[FrameOutcome]:
    return [est.process(m, m.t_capture_s) for m in _measurements()]


@pytest.mark.parametrize("pairs", [1, 2, 3])
def test_the_trigger_waits_for_its_pairs_and_feeds_their_points(pairs):
    est = build_estimator(PipelineConfig(method="plane", throw_start_confirm_pairs=pairs),
                          CENTER, -0.3)  # fmt: skip
    outs = _run(est)
    k_fire = next(i for i, o in enumerate(outs) if o.throw_started)
    first_moving = next(i for i, m in enumerate(_measurements()) if m.t_capture_s > T_RELEASE)
    assert k_fire == first_moving + pairs - 1  # the pair (first_moving-1, first_moving) is fast
    assert outs[k_fire].prediction is not None or pairs < 3
    assert est.predictor.n_used == len(outs) - k_fire + pairs - 1  # the confirming points too


def test_the_same_measurements_give_the_same_targets():
    pcfg = PipelineConfig(method="min-distance")
    a, b = build_estimator(pcfg, CENTER, -0.3), build_estimator(pcfg, CENTER, -0.3)
    ta = [(o.target_t_s, None if o.target_position_C_m is None else o.target_position_C_m.tolist())
          for o in _run(a)]  # fmt: skip
    tb = [(o.target_t_s, None if o.target_position_C_m is None else o.target_position_C_m.tolist())
          for o in _run(b)]  # fmt: skip
    assert ta == tb and any(t is not None for t, _ in ta)


def test_the_builder_loads_the_gmm_and_sizes_the_store(tmp_path):
    est = build_estimator(PipelineConfig(method="gmm"), CENTER, None, max_stored_points=999)
    assert est.predictor.cfg.max_stored_points == 999
    shipped = load_gmm(None)  # the shipped mixture when none is named
    assert np.array_equal(est.selector.gmm.means, shipped.means)
    with pytest.raises(ArtifactError, match="does not exist"):
        build_estimator(PipelineConfig(method="gmm", gmm_path=str(tmp_path / "no.json")),
                        CENTER, None)  # fmt: skip
    # a mixture handed in is used as is (replay: the one embedded in the log)
    gmm = load_gmm(None)
    assert build_estimator(PipelineConfig(method="gmm"), CENTER, None, gmm=gmm).selector.gmm is gmm
