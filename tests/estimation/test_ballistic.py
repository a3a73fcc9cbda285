"""BallisticPredictor: the paper's normal equations exactly, O(1) updates equal a batch refit,
the variants, covariances, outlier gating and the not-ready state."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ConfigError, NotReadyError
from quadcatch.estimation.ballistic import (
    PREDICTOR_KINDS,
    BallisticPredictor,
    PredictorConfig,
    chi2_quantile_999,
    make_predictor,
)

G = 9.81
THETA = np.array([-4.4, 2.0, 0.05, 0.01, -0.5 * G, 2.0, 0.3])  # a 2 m throw, τ from t0


def truth(tau, th=THETA):
    tau = np.asarray(tau, dtype=float)
    return np.stack(
        [th[0] * tau + th[1], th[2] * tau + th[3], (th[4] * tau + th[5]) * tau + th[6]], axis=-1
    )


T0 = 10.0
TAUS = np.arange(12) / 30.0


def feed(pred, taus=TAUS, pts=None, covs=None):
    pts = truth(taus) if pts is None else pts
    used = []
    for i, tau in enumerate(taus):
        used.append(pred.update(T0 + tau, pts[i], None if covs is None else covs[i]))
    return used


@pytest.mark.parametrize("kind", PREDICTOR_KINDS)
def test_noiseless_parabola_gives_exact_coefficients(kind):
    pred = make_predictor(kind)
    assert all(feed(pred))
    assert pred.ready and pred.n_used == len(TAUS) and pred.t0 == T0
    np.testing.assert_allclose(pred.theta(), THETA, atol=1e-9)
    c = pred.coefficients()
    assert set(c) == {"x", "y", "z"} and len(c["x"]) == 2 and len(c["z"]) == 3
    np.testing.assert_allclose(pred.position(T0 + 0.5), truth(0.5), atol=1e-9)
    np.testing.assert_allclose(
        pred.velocity(T0 + 0.2), [THETA[0], THETA[2], 2 * THETA[4] * 0.2 + THETA[5]], atol=1e-9
    )
    t = pred.time_at_x(0.25)
    assert t == pytest.approx(T0 + (0.25 - THETA[1]) / THETA[0])


def paper_batch(taus, pts, lam=1.0, g=G):
    """The paper's normal equations written out literally (Sec. III-C)."""
    n = len(taus)
    t1, t2, t3, t4 = (np.sum(taus**k) for k in (1, 2, 3, 4))
    A_lin = np.array([[t2, t1], [t1, n]])
    out = []
    for ax in (0, 1):
        out += list(np.linalg.solve(A_lin, [np.sum(pts[:, ax] * taus), np.sum(pts[:, ax])]))
    z = pts[:, 2]
    A = np.array([[t4 + lam, t3, t2], [t3, t2, t1], [t2, t1, n]])
    rhs = [np.sum(z * taus**2) - lam * 0.5 * g, np.sum(z * taus), np.sum(z)]
    out += list(np.linalg.solve(A, rhs))
    return np.array(out)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(3, 20),
    lam=st.floats(0.0, 5.0),
    g=st.floats(9.0, 10.0),
)
def test_running_sums_equal_the_papers_normal_equations(seed, n, lam, g):
    rng = np.random.default_rng(seed)
    taus = np.sort(rng.uniform(0, 0.5, n)) + np.arange(n) * 1e-3
    pts = truth(taus) + rng.normal(0, 0.02, (n, 3))
    pred = BallisticPredictor(
        PredictorConfig(kind="paper", ridge_lambda=lam, gravity_m_s2=g, gate=False)
    )
    for tau, p in zip(taus, pts, strict=True):
        pred.update(T0 + tau, p)
    # t0 is the first point: shift the batch's times the same way
    np.testing.assert_allclose(
        pred.theta(), paper_batch(taus - taus[0], pts, lam, g), rtol=1e-7, atol=1e-7
    )


def test_paper_ridge_pulls_towards_minus_half_g():
    # with only 3 noisy points, λ = 1 keeps a_z near −g/2 where plain OLS wanders
    rng = np.random.default_rng(0)
    err_paper, err_ols = [], []
    for _ in range(200):
        taus = TAUS[:3]
        pts = truth(taus) + rng.normal(0, 0.01, (3, 3))
        p, o = make_predictor("paper", gate=False), make_predictor("ols", gate=False)
        feed(p, taus, pts)
        feed(o, taus, pts)
        err_paper.append(abs(p.theta()[4] + G / 2))
        err_ols.append(abs(o.theta()[4] + G / 2))
    assert np.median(err_paper) < 0.5 * np.median(err_ols)


def test_weighted_equals_batch_weighted_least_squares():
    rng = np.random.default_rng(1)
    covs = []
    for _ in TAUS:
        A = rng.normal(0, 0.01, (3, 3))
        covs.append(A @ A.T + 1e-5 * np.eye(3))
    pts = truth(TAUS) + rng.normal(0, 0.01, (len(TAUS), 3))
    # gate on: every update queries the fit, so the recursive (RLS) path carries it forward;
    # gate off: the information matrix is inverted once at the query — both must agree
    pred = make_predictor("weighted", gate=True)
    assert all(feed(pred, TAUS, pts, covs))
    batch = make_predictor("weighted", gate=False)
    feed(batch, TAUS, pts, covs)
    np.testing.assert_allclose(pred.theta(), batch.theta(), rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(
        pred.parameter_covariance(), batch.parameter_covariance(), rtol=1e-7, atol=1e-14
    )
    assert pred.chi2() == pytest.approx(batch.chi2(), rel=1e-7)
    H = []
    for tau in TAUS:
        h = np.zeros((3, 7))
        h[0, :2] = [tau, 1]
        h[1, 2:4] = [tau, 1]
        h[2, 4:] = [tau * tau, tau, 1]
        H.append(h)
    w_prior = 1.0 / pred.cfg.prior_sigma_az_m_s2**2
    info = sum(h.T @ np.linalg.inv(c) @ h for h, c in zip(H, covs, strict=True))
    eta = sum(h.T @ np.linalg.inv(c) @ p for h, c, p in zip(H, covs, pts, strict=True))
    info[4, 4] += w_prior
    eta[4] += -0.5 * G * w_prior
    np.testing.assert_allclose(pred.theta(), np.linalg.solve(info, eta), rtol=1e-8, atol=1e-9)


def test_known_g_fixes_the_curvature():
    rng = np.random.default_rng(2)
    pred = make_predictor("known-g")
    feed(pred, TAUS, truth(TAUS) + rng.normal(0, 0.01, (len(TAUS), 3)))
    assert pred.theta()[4] == -0.5 * G
    assert pred.n_params_z == 2


def test_fewer_than_three_points_is_not_ready_not_an_error():
    pred = BallisticPredictor()
    assert pred.update(1.0, [2.0, 0.0, 0.5]) is True
    assert pred.update(1.033, [1.85, 0.0, 0.55]) is True
    assert not pred.ready and pred.n_used == 2 and pred.t0 == 1.0
    for query in (
        lambda: pred.position(1.2),
        lambda: pred.velocity(1.2),
        lambda: pred.time_at_x(0.25),
        pred.coefficients,
        lambda: pred.covariance(1.2),
    ):
        with pytest.raises(NotReadyError, match="at least 3"):
            query()
    with pytest.raises(NotReadyError):
        _ = BallisticPredictor().t0


def test_ols_degree_drop_stays_not_ready():
    # three points at two (numerically) distinct times cannot determine a parabola without the
    # prior; times must increase, so the pair is 1e-12 s apart
    pts = ((0.0, [2, 0, 0.5]), (1e-12, [2.01, 0, 0.5]), (0.033, [1.85, 0, 0.55]))
    ols = make_predictor("ols", gate=False)
    for t, p in pts:
        ols.update(t, p)
    assert not ols.ready
    paper = make_predictor("paper", gate=False)  # λ regularises z, but x/y need 2 times: fine
    for t, p in pts:
        paper.update(t, p)
    assert paper.ready
    one_time = make_predictor("paper")
    for _ in range(4):
        one_time.update(0.5, [2, 0, 0.5])
    assert not one_time.ready
    assert [r.reason for r in one_time.rejections] == ["time_order"] * 3


@pytest.mark.parametrize("kind", ["paper", "ols", "known-g", "weighted"])
def test_impossible_points_are_refused_with_a_reason(kind):
    p = make_predictor(kind)
    for i in range(5):
        assert p.update(0.03 * i, [2 - 0.1 * i, 0, 0.5])
    before = p.coefficients()
    assert p.update(0.05, [1.5, 0, 0.5]) is False  # earlier than the last point offered
    assert p.update(0.2, [1e200, 0, 0.5]) is False  # beyond any camera's range
    assert p.update(0.21, [float("nan"), 0, 0.5]) is False
    assert [r.reason for r in p.rejections[-3:]] == ["time_order", "out_of_range", "nan"]
    assert p.coefficients() == before
    first = make_predictor(kind)
    assert first.update(0.0, [1e308, 0, 0.5]) is False
    for i in range(1, 5):
        first.update(0.03 * i, [2 - 0.1 * i, 0, 0.5])
    assert all(math.isfinite(v) for c in first.coefficients().values() for v in c)


def test_covariance_from_noise_model_then_residuals():
    sigma = 0.01
    pred = make_predictor("paper", measurement_sigma_m=sigma, gate=False)
    feed(pred, TAUS[:4])
    # 4 points < 2 + 3 for x: the noise model alone, σ² h A⁻¹ hᵀ
    tau = 0.45
    n, t1, t2 = 4, np.sum(TAUS[:4]), np.sum(TAUS[:4] ** 2)
    var_x = sigma**2 * np.array([tau, 1]) @ np.linalg.inv([[t2, t1], [t1, n]]) @ [tau, 1]
    assert pred.covariance(T0 + tau)[0, 0] == pytest.approx(var_x)
    # noise 5× larger than the model: with enough points the residuals take over
    rng = np.random.default_rng(3)
    big = make_predictor("paper", measurement_sigma_m=sigma, gate=False)
    feed(big, TAUS, truth(TAUS) + rng.normal(0, 5 * sigma, (len(TAUS), 3)))
    small = make_predictor("paper", measurement_sigma_m=sigma, gate=False)
    feed(small, TAUS)
    ratio = big.covariance(T0 + tau)[0, 0] / small.covariance(T0 + tau)[0, 0]
    assert 8 < ratio < 60
    C = big.covariance(T0 + tau)
    np.testing.assert_allclose(C, C.T)
    P = big.parameter_covariance()
    assert P.shape == (7, 7) and np.all(np.linalg.eigvalsh(P) > 0)


@pytest.mark.parametrize("kind", PREDICTOR_KINDS)
def test_covariance_is_calibrated(kind):
    rng = np.random.default_rng(4)
    sigma = 0.01
    errs, vars_ = [], []
    for _ in range(300):
        pred = make_predictor(kind, measurement_sigma_m=sigma, gate=False)
        pts = truth(TAUS[:8]) + rng.normal(0, sigma, (8, 3))
        feed(pred, TAUS[:8], pts)
        errs.append(pred.position(T0 + 0.45) - truth(0.45))
        vars_.append(np.diag(pred.covariance(T0 + 0.45)))
    emp = np.var(np.array(errs), axis=0)
    pred_var = np.mean(np.array(vars_), axis=0)
    np.testing.assert_allclose(emp[:2], pred_var[:2], rtol=0.35)


def test_converges_with_more_points():
    rng = np.random.default_rng(5)
    e_few, e_many = [], []
    for _ in range(100):
        taus = np.arange(14) / 30
        pts = truth(taus) + rng.normal(0, 0.01, (14, 3))
        few, many = make_predictor("paper"), make_predictor("paper")
        feed(few, taus[:4], pts[:4])
        feed(many, taus, pts)
        e_few.append(np.linalg.norm(few.position(T0 + 0.45) - truth(0.45)))
        e_many.append(np.linalg.norm(many.position(T0 + 0.45) - truth(0.45)))
    assert np.mean(e_many) < 0.4 * np.mean(e_few)
    assert np.mean(e_many) < 0.015


def test_weighted_beats_unweighted_with_range_dependent_noise():
    rng = np.random.default_rng(6)
    taus = np.arange(10) / 30
    z_range = 2.0 - 4.4 * taus  # distance to the camera shrinks
    sig = 0.002 + 0.01 * (z_range / 2.0) ** 2 * 3
    e_w, e_p = [], []
    for _ in range(200):
        pts = truth(taus) + rng.normal(0, 1, (10, 3)) * sig[:, None]
        covs = [np.eye(3) * s * s for s in sig]
        w, p = (
            make_predictor("weighted"),
            make_predictor("paper", measurement_sigma_m=float(sig.mean())),
        )
        feed(w, taus, pts, covs)
        feed(p, taus, pts)
        e_w.append(np.sum((w.position(T0 + 0.45) - truth(0.45)) ** 2))
        e_p.append(np.sum((p.position(T0 + 0.45) - truth(0.45)) ** 2))
    assert np.mean(e_w) < 0.8 * np.mean(e_p)


@pytest.mark.parametrize("kind", PREDICTOR_KINDS)
def test_late_outlier_is_rejected_and_reported(kind):
    rng = np.random.default_rng(7)
    pts = truth(TAUS) + rng.normal(0, 0.005, (len(TAUS), 3))
    pts[8] += [0.0, 0.25, 0.0]
    pred = make_predictor(kind)
    used = feed(pred, TAUS, pts)
    assert used[8] is False and sum(used) == len(TAUS) - 1
    assert [r.reason for r in pred.rejections] == ["gate"]
    assert pred.rejections[0].t_s == pytest.approx(T0 + TAUS[8])
    assert pred.rejections[0].mahalanobis2 > pred.cfg.gate_chi2
    assert np.linalg.norm(pred.position(T0 + 0.45) - truth(0.45)) < 0.03


@pytest.mark.parametrize("kind", PREDICTOR_KINDS)
@pytest.mark.parametrize("where", [0, 1, 2])
def test_early_outlier_does_not_poison_the_fit(kind, where):
    rng = np.random.default_rng(8 + where)
    pts = truth(TAUS) + rng.normal(0, 0.005, (len(TAUS), 3))
    pts[where] += [0.3, -0.2, 0.3]
    pred = make_predictor(kind)
    feed(pred, TAUS, pts)
    assert (T0 + TAUS[where]) not in pred.accepted_times()
    assert pred.n_used == len(TAUS) - 1
    assert any(r.t_s == pytest.approx(T0 + TAUS[where]) for r in pred.rejections)
    assert np.linalg.norm(pred.position(T0 + 0.45) - truth(0.45)) < 0.03


def test_gate_off_uses_everything():
    pts = truth(TAUS).copy()
    pts[8] += [0.0, 0.25, 0.0]
    pred = make_predictor("paper", gate=False)
    assert all(feed(pred, TAUS, pts))


def test_non_finite_measurement_is_rejected_with_reason():
    pred = make_predictor("paper")
    feed(pred, TAUS[:4])
    assert pred.update(T0 + 0.2, [math.nan, 0, 0]) is False
    assert pred.rejections[-1].reason == "nan"
    assert pred.n_used == 4
    with pytest.raises(ValueError, match="3-vector"):
        pred.update(T0 + 0.2, [1.0, 2.0])
    with pytest.raises(ValueError, match="3×3"):
        pred.update(T0 + 0.2, [1.0, 2.0, 3.0], np.eye(2))


def test_reset_forgets_everything():
    pred = make_predictor("weighted")
    feed(pred)
    pred.reset()
    assert not pred.ready and pred.n_used == 0 and pred.rejections == []
    feed(pred, TAUS + 1.0)
    assert pred.t0 == T0 + 1.0


def test_update_measurement_skips_rejected():
    from quadcatch.perception.measurement import Measurement

    pred = make_predictor("weighted")
    assert pred.update_measurement(Measurement.rejected(0.0, 0.0, "no_depth")) is False
    m = Measurement(0.0, 0.03, p_C_m=np.array([2.0, 0, 0.5]), cov_C_m2=np.eye(3) * 1e-4)
    assert pred.update_measurement(m) is True


def test_config_and_factory_validation():
    with pytest.raises(ConfigError, match="unknown predictor"):
        make_predictor("kalman")
    for kwargs in (
        {"kind": "x"},
        {"ridge_lambda": -1.0},
        {"gravity_m_s2": 0.0},
        {"gate_chi2": 0.0},
    ):
        with pytest.raises(ConfigError):
            PredictorConfig(**kwargs)
    assert make_predictor("ols").cfg.ridge_lambda == 0.0
    assert make_predictor().cfg.ridge_lambda == 1.0 and make_predictor().cfg.gravity_m_s2 == G


def test_chi2_quantile_approximation():
    # reference values of the χ² 0.999 quantile
    for dof, q in ((3, 16.266), (6, 22.458), (10, 29.588), (30, 59.703)):
        assert chi2_quantile_999(dof) == pytest.approx(q, rel=0.02)


@pytest.mark.parametrize("kind", PREDICTOR_KINDS)
def test_a_late_burst_of_outliers_is_rejected_and_the_fit_kept(kind):
    # three consecutive outliers after the early window trigger a re-examination, which must
    # keep the (better-supported) fit; the moments the weighted fit skipped are caught up
    taus = np.arange(16) / 30
    rng = np.random.default_rng(11)
    pts = truth(taus) + rng.normal(0, 0.005, (16, 3))
    pts[10:13] += [0.0, 0.3, 0.2]
    pred = make_predictor(kind)
    used = feed(pred, taus, pts)
    assert used[10:13] == [False, False, False] and all(used[:10]) and all(used[13:])
    assert pred.n_used == 13
    np.testing.assert_allclose(pred.position(T0 + 0.6), truth(0.6), atol=0.03)
    batch = make_predictor(kind, gate=False)
    keep = [i for i in range(16) if used[i]]
    feed(batch, taus[keep], pts[keep])
    np.testing.assert_allclose(pred.theta(), batch.theta(), rtol=1e-7, atol=1e-9)


def test_weighted_moment_sums_catch_up_exactly():
    # past the early window the recursive state alone carries the weighted fit; inverting the
    # information rebuilt from the moment sums (after catching up) must give the same answer
    rng = np.random.default_rng(12)
    taus = np.arange(14) / 30
    pts = truth(taus) + rng.normal(0, 0.005, (14, 3))
    pred = make_predictor("weighted")
    feed(pred, taus, pts, [np.eye(3) * 2.5e-5] * 14)
    recursive = pred.theta()
    assert pred._unsummed  # the fast path was taken
    pred._rls = None  # force the information-form solve
    pred._dirty = True
    np.testing.assert_allclose(pred.theta(), recursive, rtol=1e-9, atol=1e-10)
    assert not pred._unsummed
