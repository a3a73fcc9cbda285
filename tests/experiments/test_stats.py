"""Intervals against published values (Newcombe 1998, Tables I and II) and their invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats as sps

from quadcatch.errors import InputError
from quadcatch.experiments.stats import (
    compare_rates,
    mean_interval,
    newcombe_difference,
    wilson_interval,
    z_value,
)


@pytest.mark.parametrize(
    ("k", "n", "lo", "hi"),
    [  # Newcombe (1998), Stat. Med. 17:857, Table I, method 3 (Wilson score, no correction)
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_matches_newcombes_table(k: int, n: int, lo: float, hi: float) -> None:
    assert wilson_interval(k, n) == pytest.approx((lo, hi), abs=6e-5)


def test_the_papers_table_i_numbers_have_wide_intervals() -> None:
    lo, hi = wilson_interval(40, 50)  # GMM 80 % of 50 throws
    assert (lo, hi) == pytest.approx((0.6696, 0.8876), abs=1e-4)
    lo, hi = wilson_interval(6, 10)  # GMM 60 % of 10 low throws
    assert hi - lo > 0.5


@pytest.mark.parametrize(
    ("k1", "n1", "k2", "n2", "d", "lo", "hi"),
    [  # Newcombe (1998), Stat. Med. 17:873, Table II, method 10 (hybrid score)
        (56, 70, 48, 80, 0.2, 0.0524, 0.3339),
        (9, 10, 3, 10, 0.6, 0.1705, 0.8090),
        (0, 10, 0, 20, 0.0, -0.1611, 0.2775),  # no successes: the two Wilson upper bounds
        (10, 10, 0, 20, 1.0, 0.6791, 1.0),  # clamped at 1
    ],
)
def test_newcombe_matches_the_published_intervals(k1, n1, k2, n2, d, lo, hi) -> None:
    got = newcombe_difference(k1, n1, k2, n2)
    assert got == pytest.approx((d, lo, hi), abs=6e-5)


@given(
    st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))),
    st.sampled_from([0.8, 0.95, 0.99]),
)
def test_wilson_agrees_with_scipys_binomtest(kn, confidence) -> None:
    # a second library's Wilson interval (scipy.stats.binomtest(...).proportion_ci)
    k, n = kn
    ci = sps.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    assert wilson_interval(k, n, confidence) == pytest.approx((ci.low, ci.high), abs=1e-12)


@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_contains_the_rate_stays_in_unit_interval_and_is_symmetric(kn) -> None:
    k, n = kn
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    lo2, hi2 = wilson_interval(n - k, n)
    assert (lo, hi) == pytest.approx((1 - hi2, 1 - lo2), abs=1e-12)


@given(st.integers(1, 200).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wider_confidence_gives_a_wider_interval(kn) -> None:
    k, n = kn
    lo95, hi95 = wilson_interval(k, n, 0.95)
    lo99, hi99 = wilson_interval(k, n, 0.99)
    assert lo99 <= lo95 + 1e-12 and hi99 >= hi95 - 1e-12


def test_zero_throws_is_no_information_and_bad_counts_are_refused() -> None:
    assert wilson_interval(0, 0) == (0.0, 1.0)
    for k, n in [(3, 2), (-1, 5), (1, -1)]:
        with pytest.raises(InputError, match="0 ≤ successes ≤ n"):
            wilson_interval(k, n)
    with pytest.raises(InputError, match="confidence"):
        z_value(1.5)
    with pytest.raises(InputError, match="at least one throw"):
        newcombe_difference(0, 0, 1, 2)


def test_z_value_is_the_normal_quantile() -> None:
    assert z_value(0.95) == pytest.approx(1.959964, abs=1e-6)


def test_compare_rates_gives_fishers_p_value() -> None:
    c = compare_rates(6, 10, 0, 10)  # the paper's low throws: GMM 6/10 vs plane 0/10
    assert c.difference == pytest.approx(0.6)
    assert c.p_value == pytest.approx(sps.fisher_exact([[6, 4], [0, 10]])[1])
    assert c.p_value < 0.05 and c.ci95[0] > 0


def test_mean_interval_is_students_t() -> None:
    x = np.array([14.0, 15.0, 16.0, 17.0])
    m, lo, hi = mean_interval(x)
    half = sps.t.ppf(0.975, 3) * np.std(x, ddof=1) / 2.0
    assert (m, lo, hi) == pytest.approx((15.5, 15.5 - half, 15.5 + half))
    assert mean_interval([]) == (None, None, None)
    assert mean_interval([3.0]) == (3.0, None, None)
    with pytest.raises(InputError, match="non-finite"):
        mean_interval([1.0, float("nan")])
