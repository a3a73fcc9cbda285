"""The predictors package (estimation/predictors/): one class per fit under one base, made by
kind from the base, by name from the registry, surviving a pickle (campaign workers) and a
re-examination as the same class; the closed forms' z solves against numpy's least squares."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from quadcatch.estimation.predictors import (
    PREDICTOR_KINDS,
    BallisticPredictor,
    KnownGPredictor,
    OlsPredictor,
    PaperPredictor,
    PredictorConfig,
    WeightedPredictor,
    make_predictor,
)

CLASSES = {"paper": PaperPredictor, "ols": OlsPredictor, "known-g": KnownGPredictor,
           "weighted": WeightedPredictor}  # fmt: skip
G = 9.81


def _throw(pred: BallisticPredictor, n: int = 12, noise: float = 0.0, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    for k in range(n):
        t = 0.1 + k / 30
        tau = k / 30
        p = np.array([2.0 - 4.4 * tau, 0.05 * tau, 0.4 + 2.0 * tau - 0.5 * G * tau * tau])
        cov = np.eye(3) * 1e-4 if isinstance(pred, WeightedPredictor) else None
        pred.update(t, p + rng.normal(0.0, noise, 3), cov)


@pytest.mark.parametrize("kind", PREDICTOR_KINDS)
def test_one_class_per_kind(kind):
    assert set(CLASSES) == set(PREDICTOR_KINDS) == set(BallisticPredictor.by_kind)
    assert type(BallisticPredictor(PredictorConfig(kind=kind))) is CLASSES[kind]
    p = make_predictor(kind)
    assert type(p) is CLASSES[kind] and p.kind == kind
    _throw(p, noise=0.002)
    back = pickle.loads(pickle.dumps(p))
    assert type(back) is CLASSES[kind]
    np.testing.assert_array_equal(back.theta(), p.theta())


def test_ols_has_no_ridge_and_known_g_knows_g():
    assert make_predictor("ols").cfg.ridge_lambda == 0.0
    kg = make_predictor("known-g")
    _throw(kg, noise=0.01)
    assert kg.n_params_z == 2 and kg.coefficients()["z"][0] == -0.5 * G
    ols = make_predictor("ols")
    _throw(ols)
    assert ols.coefficients()["z"][0] == pytest.approx(-0.5 * G, abs=1e-6)  # noiseless: exact


def test_the_paper_z_solve_is_ridge_least_squares():
    """z's normal equations with λ on Στ⁴ and −λg/2 on Σzτ²: least squares with one pseudo-row
    √λ·(τ² coefficient) = √λ·(−g/2)."""
    pred = make_predictor("paper")
    _throw(pred, noise=0.003, seed=3)
    taus = np.array([t - pred.t0 for t in pred.accepted_times()])
    assert len(taus) == 12  # none gated away
    rng = np.random.default_rng(3)
    zs = []
    for k in range(12):
        tau = k / 30
        p = np.array([2.0 - 4.4 * tau, 0.05 * tau, 0.4 + 2.0 * tau - 0.5 * G * tau * tau])
        zs.append((p + rng.normal(0.0, 0.003, 3))[2])
    lam = pred.cfg.ridge_lambda
    A = np.vstack([np.stack([taus**2, taus, np.ones_like(taus)], 1), [np.sqrt(lam), 0.0, 0.0]])
    b = np.append(zs, -np.sqrt(lam) * 0.5 * G)
    np.testing.assert_allclose(pred.coefficients()["z"], np.linalg.lstsq(A, b, rcond=None)[0],
                               rtol=1e-9, atol=1e-9)  # fmt: skip


def test_a_reexamination_keeps_the_class():
    """Three points off the fit in a row make the predictor try them alone: with the class of
    its own kind."""
    for kind, cls in CLASSES.items():
        p = make_predictor(kind)
        _throw(p, n=8)
        for k in range(4):  # a second throw from elsewhere: rejected, then re-examined
            t = 0.5 + k / 30
            cov = np.eye(3) * 1e-4 if kind == "weighted" else None
            p.update(t, np.array([1.0 - 3.0 * k / 30, 0.5, 0.2]), cov)
        assert type(p) is cls and p.ready


def test_a_fit_without_its_solve_cannot_be_made():
    class Half(BallisticPredictor):  # the shared part only: no solve, no covariance, no gate
        pass

    with pytest.raises(TypeError, match="abstract"):
        Half(PredictorConfig())
