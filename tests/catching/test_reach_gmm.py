"""ReachGmm: BIC model selection, the density against scipy, versioned JSON (never pickle) and
clear errors on every malformed file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import multivariate_normal

from quadcatch.catching.reach_gmm import (
    DEFAULT_GMM_PATH,
    FORMAT,
    VERSION,
    ReachGmm,
    gmm_json,
    load_gmm,
)
from quadcatch.errors import ArtifactError, ConfigError, DataError

CENTER = np.array([0.215, 0.0, -0.067])


def one_cluster(n=100, seed=0):
    rng = np.random.default_rng(seed)
    return rng.multivariate_normal(CENTER, np.diag([0.02, 0.04, 0.03]) ** 2, n)


def test_bic_picks_one_component_for_one_cluster():
    gm = ReachGmm.fit(one_cluster(), k_max=4, seed=0)
    assert gm.n_components == 1
    assert [r["k"] for r in gm.bic] == [1, 2, 3, 4]
    assert min(gm.bic, key=lambda r: r["bic"])["k"] == 1
    np.testing.assert_allclose(gm.means[0], CENTER, atol=0.01)


def test_bic_picks_two_for_two_separated_clusters():
    a = one_cluster(80, 1)
    b = one_cluster(80, 2) + np.array([0.0, 0.3, 0.0])
    gm = ReachGmm.fit(np.vstack([a, b]), k_max=4, seed=0)
    assert gm.n_components == 2
    np.testing.assert_allclose(sorted(gm.means[:, 1]), [0.0, 0.3], atol=0.02)


def test_logpdf_matches_scipy():
    rng = np.random.default_rng(3)
    w = np.array([0.2, 0.5, 0.3])
    means = CENTER + rng.normal(0, 0.1, (3, 3))
    covs = []
    for _ in range(3):
        A = rng.normal(0, 0.05, (3, 3))
        covs.append(A @ A.T + 1e-4 * np.eye(3))
    gm = ReachGmm(w, means, np.array(covs))
    X = CENTER + rng.normal(0, 0.1, (50, 3))
    ref = np.log(
        sum(wi * multivariate_normal(m, c).pdf(X) for wi, m, c in zip(w, means, covs, strict=True))
    )
    np.testing.assert_allclose(gm.logpdf(X), ref, rtol=1e-10)
    assert gm.logpdf(X[0]) == pytest.approx(ref[0])
    assert gm.mahalanobis2(means[1], 1) == pytest.approx(0.0)


def test_save_load_round_trip_is_json(tmp_path):
    gm = ReachGmm.fit(one_cluster(), k_max=3, seed=1)
    path = gm.save(tmp_path / "sub" / "gmm.json")
    d = json.loads(path.read_text())  # plain JSON: no pickle anywhere
    assert d["format"] == FORMAT and d["version"] == VERSION
    assert d["frame"] == "C" and d["units"] == "m" and d["selected_k"] == 1
    assert d["n_points"] == 100 and len(d["bic"]) == 3
    back = ReachGmm.load(path)
    np.testing.assert_array_equal(back.means, gm.means)
    np.testing.assert_array_equal(back.covariances, gm.covariances)
    assert back.bic == gm.bic and back.meta["seed"] == 1


def good_dict():
    return ReachGmm(np.array([1.0]), np.array([CENTER]), np.array([np.eye(3) * 1e-3])).to_dict()


@pytest.mark.parametrize(
    ("mutate", "what"),
    [
        (lambda d: d.update(format="something"), "'format'"),
        (lambda d: d.update(version=2), "version 2 is not supported"),
        (lambda d: d.update(frame="world"), "frame/units"),
        (lambda d: d.pop("means"), "missing key"),
        (lambda d: d.update(means=[[0.0, 0.0]]), "means must be"),
        (lambda d: d.update(weights=[0.5]), "sum to 1"),
        (lambda d: d.update(covariances=[[[1, 0, 0], [0, -1, 0], [0, 0, 1]]]), "positive definite"),
        (lambda d: d.update(covariances=[[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]]), "symmetric"),
        (lambda d: d.update(weights=["a"]), "numeric"),
        (lambda d: d.update(bic=[{"k": 1}]), "'bic'"),
    ],
)
def test_malformed_files_are_refused_with_the_reason(tmp_path, mutate, what):
    d = good_dict()
    mutate(d)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ArtifactError, match=what) as exc:
        ReachGmm.load(p)
    assert str(p) in str(exc.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(ArtifactError, match="does not exist"):
        ReachGmm.load(tmp_path / "missing.json")
    p = tmp_path / "x.json"
    p.write_text("{not json")
    with pytest.raises(ArtifactError, match="not valid JSON"):
        ReachGmm.load(p)
    p.write_text("[1, 2]")
    with pytest.raises(ArtifactError, match="JSON object"):
        ReachGmm.load(p)


def test_fit_and_constructor_validation():
    with pytest.raises(DataError, match=r"\(N, 3\)"):
        ReachGmm.fit(np.zeros((10, 2)))
    with pytest.raises(DataError, match="at least 4"):
        ReachGmm.fit(np.zeros((3, 3)))
    with pytest.raises(DataError, match="NaN"):
        ReachGmm.fit(np.full((10, 3), np.nan))
    with pytest.raises(ConfigError, match="k_max"):
        ReachGmm.fit(one_cluster(), k_max=0)
    with pytest.raises(ConfigError, match="positive definite"):
        ReachGmm(np.array([1.0]), np.array([CENTER]), np.zeros((1, 3, 3)))


def test_quartics_along_a_parabola_are_exact():
    rng = np.random.default_rng(7)
    w = np.array([0.6, 0.4])
    means = CENTER + rng.normal(0, 0.05, (2, 3))
    covs = np.array([np.diag([0.03, 0.04, 0.05]) ** 2, np.diag([0.05, 0.02, 0.03]) ** 2])
    gm = ReachGmm(w, means, covs)
    P0, P1, P2 = np.array([2.0, 0.02, 0.5]), np.array([-4.0, -0.05, 1.0]), np.array([0, 0, -4.905])
    Q, log_norm = gm.quartics_along(P0, P1, P2)
    taus = np.linspace(0.0, 0.5, 11)
    powers = np.stack([taus**j for j in range(5)], axis=1)
    comp = log_norm - 0.5 * powers @ Q
    ref = gm.logpdf(P0 + taus[:, None] * P1 + taus[:, None] ** 2 * P2)
    np.testing.assert_allclose(logsumexp(comp, axis=1), ref, rtol=1e-10)


def test_missing_and_malformed_gmm_files(tmp_path):
    with pytest.raises(ArtifactError, match="does not exist"):
        load_gmm(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(ArtifactError):
        load_gmm(bad)
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps({"format": "something else"}), encoding="utf-8")
    with pytest.raises(ArtifactError):
        load_gmm(wrong)


def test_the_shipped_mixture_loads_and_embeds():
    assert len(load_gmm(None).weights) >= 1
    assert gmm_json(None) == json.loads(DEFAULT_GMM_PATH.read_text(encoding="utf-8"))
