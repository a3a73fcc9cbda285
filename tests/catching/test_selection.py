"""Catch-point selection: closed-form fixtures, exactness against dense sampling (hypothesis),
the search horizon and every falsy reason."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.catching.selection import (
    CatchTarget,
    GmmMaxLikelihood,
    MinDistanceToCenter,
    PlaneIntersection,
    SearchHorizon,
    _real_roots_cubic,
    make_selector,
)
from quadcatch.errors import ConfigError
from quadcatch.estimation.ballistic import make_predictor

G = 9.81
CENTER = np.array([0.215, 0.0, -0.067])


def predictor(theta, t0=5.0, kind="paper"):
    """A predictor fitted to a noiseless parabola with coefficients θ (τ from t0)."""
    pred = make_predictor(kind, gate=False)
    for tau in np.arange(6) / 30:
        p = [
            theta[0] * tau + theta[1],
            theta[2] * tau + theta[3],
            (theta[4] * tau + theta[5]) * tau + theta[6],
        ]
        pred.update(t0 + tau, p)
    return pred


THETA = (-3.97, 2.0, -0.04, 0.02, -0.5 * G, 0.95, 0.5)


def future_samples(pred, t_now, sel, n=4000):
    tr_end = sel.horizon
    ts = np.linspace(t_now, t_now + tr_end.max_time_s, n)
    pts = np.array([pred.position(t) for t in ts])
    keep = (pts[:, 0] >= tr_end.body_plane_x_m) & (pts[:, 2] >= tr_end.ground_z_m)
    # only the part before the first exit counts
    if not keep.all():
        first_out = int(np.argmin(keep))
        pts, ts = pts[:first_out], ts[:first_out]
    return ts, pts


def test_plane_intersection_closed_form():
    pred = predictor(THETA)
    tgt = PlaneIntersection(x_offset_m=0.25).select(pred, 5.1)
    tau = (0.25 - THETA[1]) / THETA[0]
    assert tgt and tgt.reason is None
    assert tgt.t_s == pytest.approx(5.0 + tau)
    np.testing.assert_allclose(tgt.position_m, pred.position(5.0 + tau), atol=1e-12)
    assert tgt.position_m[0] == pytest.approx(0.25)


def test_min_distance_exact_fixture():
    # a straight horizontal line (a_z = 0 via known-g off: use ols) passing 0.1 m above c
    theta = (-4.0, 2.0, 0.0, CENTER[1], 0.0, 0.0, CENTER[2] + 0.1)
    pred = predictor(theta, kind="ols")
    tgt = MinDistanceToCenter(center_m=CENTER).select(pred, 5.0)
    assert tgt.position_m[0] == pytest.approx(CENTER[0], abs=1e-9)
    assert tgt.score == pytest.approx(0.1, abs=1e-9)


def test_gmm_known_maximiser_on_the_trajectory():
    pred = predictor(THETA)
    t_star = 5.0 + 0.40
    mu = pred.position(t_star)
    for k in (1, 3):
        w = np.full(k, 1.0 / k)
        means = np.array([mu + np.array([0.0, 0.6 * i, 0.6 * i]) for i in range(k)])
        covs = np.array([np.diag([0.02, 0.03, 0.04]) ** 2] * k)
        tgt = GmmMaxLikelihood(ReachGmm(w, means, covs)).select(pred, 5.1)
        assert tgt.t_s == pytest.approx(t_star, abs=2e-4 if k > 1 else 1e-9)
        np.testing.assert_allclose(tgt.position_m, mu, atol=1e-3 if k > 1 else 1e-9)


@settings(max_examples=40, deadline=None)
@given(
    vx=st.floats(-6.0, -2.0),
    vy=st.floats(-0.5, 0.5),
    vz=st.floats(-1.0, 2.5),
    z0=st.floats(0.2, 0.8),
    cx=st.floats(0.1, 0.4),
    cz=st.floats(-0.3, 0.2),
    t_now=st.floats(5.0, 5.2),
)
def test_min_distance_is_no_farther_than_any_sampled_future_point(vx, vy, vz, z0, cx, cz, t_now):
    pred = predictor((vx, 2.0, vy, 0.0, -0.5 * G, vz, z0))
    sel = MinDistanceToCenter(center_m=(cx, 0.0, cz))
    tgt = sel.select(pred, t_now)
    if not tgt:
        assert tgt.reason in {"already_past", "never_in_reach"}
        return
    np.testing.assert_allclose(pred.position(tgt.t_s), tgt.position_m, atol=1e-12)  # on it
    assert tgt.t_s >= t_now - 1e-12
    _ts, pts = future_samples(pred, t_now, sel)
    d = np.linalg.norm(pts - [cx, 0.0, cz], axis=1)
    assert tgt.score <= d.min() + 1e-9
    assert tgt.score == pytest.approx(np.linalg.norm(tgt.position_m - [cx, 0.0, cz]))


@settings(max_examples=30, deadline=None)
@given(
    vx=st.floats(-6.0, -2.0),
    vz=st.floats(-0.5, 2.0),
    seed=st.integers(0, 10_000),
    k=st.sampled_from([1, 2, 3]),
    t_now=st.floats(5.0, 5.15),
)
def test_gmm_point_is_at_least_as_likely_as_any_sampled_future_point(vx, vz, seed, k, t_now):
    rng = np.random.default_rng(seed)
    pred = predictor((vx, 2.0, 0.0, 0.0, -0.5 * G, vz, 0.5))
    means = CENTER + rng.normal(0, [0.05, 0.05, 0.1], (k, 3))
    covs = []
    for _ in range(k):
        A = rng.normal(0, 0.04, (3, 3))
        covs.append(A @ A.T + 0.02**2 * np.eye(3))
    w = rng.dirichlet(np.ones(k))
    sel = GmmMaxLikelihood(ReachGmm(w, means, np.array(covs)))
    tgt = sel.select(pred, t_now)
    if not tgt:
        assert tgt.reason in {"already_past", "never_in_reach"}
        return
    np.testing.assert_allclose(pred.position(tgt.t_s), tgt.position_m, atol=1e-12)
    _, pts = future_samples(pred, t_now, sel, n=3000)
    best = sel.gmm.logpdf(pts).max()
    assert tgt.score >= best - 1e-6 * max(1.0, abs(best))
    assert tgt.score == pytest.approx(sel.gmm.logpdf(tgt.position_m))


@settings(max_examples=30, deadline=None)
@given(vx=st.floats(-6.0, -2.0), vz=st.floats(-1.0, 2.5), t_now=st.floats(5.0, 5.3))
def test_plane_point_lies_on_the_trajectory(vx, vz, t_now):
    pred = predictor((vx, 2.0, 0.05, 0.0, -0.5 * G, vz, 0.5))
    tgt = PlaneIntersection().select(pred, t_now)
    if tgt:
        np.testing.assert_allclose(pred.position(tgt.t_s), tgt.position_m, atol=1e-12)
        assert tgt.t_s >= t_now


def test_falsy_reasons():
    c = CatchTarget.none("moving_away")
    assert not c and c.position_m is None and c.t_s is None
    away = predictor((+3.0, 2.0, 0.0, 0.0, -0.5 * G, 1.0, 0.5))
    for sel in (PlaneIntersection(), MinDistanceToCenter(center_m=CENTER)):
        assert sel.select(away, 5.1).reason == "moving_away"
        assert sel.select(make_predictor(), 5.1).reason == "not_ready"
    pred = predictor(THETA)
    t_cross = 5.0 + (0.25 - THETA[1]) / THETA[0]
    assert PlaneIntersection().select(pred, t_cross + 0.01).reason == "already_past"
    t_body = 5.0 + (0.0 - THETA[1]) / THETA[0]
    assert MinDistanceToCenter(center_m=CENTER).select(pred, t_body + 0.01).reason == "already_past"
    # a lob that lands before reaching the catch plane
    short = predictor((-1.0, 2.0, 0.0, 0.0, -0.5 * G, 0.5, 0.2))
    assert PlaneIntersection().select(short, 5.05).reason == "never_in_reach"
    far = MinDistanceToCenter(center_m=(0.2, 1.5, 0.0), max_distance_m=0.3)
    assert far.select(pred, 5.1).reason == "never_in_reach"
    gm = ReachGmm(np.array([1.0]), np.array([[0.2, 1.5, 0.0]]), np.array([np.eye(3) * 1e-4]))
    assert GmmMaxLikelihood(gm, min_logpdf=0.0).select(pred, 5.1).reason == "never_in_reach"


def test_horizon_limits_the_search():
    pred = predictor(THETA)
    short = SearchHorizon(max_time_s=0.05)
    tgt = MinDistanceToCenter(center_m=CENTER, horizon=short).select(pred, 5.1)
    assert tgt.t_s == pytest.approx(5.15)  # the closest point lies beyond: the end of the window
    ground = SearchHorizon(ground_z_m=0.3)
    tgt = MinDistanceToCenter(center_m=CENTER, horizon=ground).select(pred, 5.1)
    assert tgt.position_m[2] == pytest.approx(0.3, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    a=st.floats(-10, 10).filter(lambda v: abs(v) > 1e-3),
    b=st.floats(-10, 10),
    c=st.floats(-10, 10),
    d=st.floats(-10, 10),
)
def test_cubic_roots_are_roots(a, b, c, d):
    roots = _real_roots_cubic(a, b, c, d)
    # numpy's real roots; a complex pair whose imaginary part is that small sits at a near-double
    # root where "real or not" is decided by rounding (2t³ + t² + 1e-14: ±1e-7 i), so not asked for
    ref = [r.real for r in np.roots([a, b, c, d]) if abs(r.imag) < 1e-9]
    scale = max(abs(a), abs(b), abs(c), abs(d))
    for r in roots:
        assert abs(((a * r + b) * r + c) * r + d) <= 1e-7 * scale * max(1.0, abs(r)) ** 3
    for r in ref:  # every numpy root is found
        assert min(abs(r - q) for q in roots) < 1e-4 * max(1.0, abs(r))


def test_degenerate_cubics():
    assert _real_roots_cubic(0, 0, 0, 0) == []
    assert _real_roots_cubic(0, 0, 2, -1) == [0.5]
    assert sorted(_real_roots_cubic(0, 1, 0, -4)) == pytest.approx([-2.0, 2.0])
    assert _real_roots_cubic(0, 1, 0, 4) == []
    assert _real_roots_cubic(1, 0, 0, 0) == pytest.approx([0.0], abs=1e-12)
    assert sorted(_real_roots_cubic(1, 1, 0, 0)) == pytest.approx([-1.0, 0.0, 0.0], abs=1e-6)


def test_make_selector_and_validation():
    assert isinstance(make_selector("plane"), PlaneIntersection)
    assert isinstance(make_selector("min-distance", center_m=CENTER), MinDistanceToCenter)
    gm = ReachGmm(np.array([1.0]), np.array([CENTER]), np.array([np.eye(3) * 1e-3]))
    assert isinstance(make_selector("gmm", gmm=gm), GmmMaxLikelihood)
    with pytest.raises(ConfigError, match="center_m"):
        make_selector("min-distance")
    with pytest.raises(ConfigError, match="ReachGmm"):
        make_selector("gmm")
    with pytest.raises(ConfigError, match="unknown catch method"):
        make_selector("closest")
    with pytest.raises(ConfigError, match="center_m"):
        MinDistanceToCenter(center_m=(0.0, math.nan, 0.0))
    with pytest.raises(ConfigError, match="in front of the body plane"):
        PlaneIntersection(x_offset_m=-0.1)
    with pytest.raises(ConfigError):
        SearchHorizon(max_time_s=0.0)


def test_gmm_single_component_score_is_its_logpdf():
    """With one component the maximum-likelihood point's score, log_norm − q/2 from the exact
    quadratic form, is the mixture's log density there."""
    pred = make_predictor("paper")
    for t in (0.0, 0.033, 0.067, 0.1, 0.133):
        pred.update(t, np.array([2.0 - 4.2 * t, 0.02 + 0.1 * t, 0.1 + 1.8 * t - 4.905 * t * t]))
    gmm = ReachGmm(
        np.array([1.0]),
        np.array([[0.215, 0.0, -0.067]]),
        np.array([np.diag([0.03, 0.05, 0.04]) ** 2]),
    )
    target = GmmMaxLikelihood(gmm).select(pred, 0.133)
    assert target
    assert target.score == pytest.approx(float(gmm.logpdf(target.position_m)), abs=1e-9)
