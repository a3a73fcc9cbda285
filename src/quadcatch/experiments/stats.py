"""Statistics for catch campaigns: success rates with honest intervals, mean power, comparisons.

The paper reports success rates from 50 throws per method (Table I) and from 10 low throws
(Sec. IV). With so few throws the sampling error is large — 40/50 is 80 % with a 95 % interval of
67–89 %, 6/10 is 60 % with 31–83 % — so every rate quadcatch reports carries its Wilson score
interval (Wilson 1927), which, unlike the normal ("Wald") interval, stays inside [0, 1] and keeps
close to its nominal coverage at small ``n`` and at rates near 0 or 1 (Brown, Cai & DasGupta 2001).

Differences of two rates use Newcombe's hybrid score interval (Newcombe 1998, method 10), built
from the two Wilson intervals, and Fisher's exact test for a p-value. Both intervals are
statsmodels' (``statsmodels.stats.proportion``), tested against Newcombe's published tables. Two
variants run on the *same* throws (paired seeds) are compared with McNemar's exact test
(:func:`mcnemar_exact`): only the throws where they disagree carry information.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

from quadcatch.errors import InputError

__all__ = [
    "RateComparison",
    "compare_rates",
    "mcnemar_exact",
    "mean_interval",
    "newcombe_difference",
    "wilson_interval",
    "z_value",
]


def z_value(confidence: float = 0.95) -> float:
    """The two-sided standard-normal quantile for ``confidence`` (1.959964 for 0.95)."""
    if not 0.0 < confidence < 1.0:
        raise InputError(f"confidence must be in (0, 1), got {confidence!r}")
    return float(sps.norm.ppf(0.5 + confidence / 2.0))


def _check_counts(successes: int, n: int) -> None:
    if isinstance(successes, bool) or isinstance(n, bool):
        raise InputError("successes and n must be integers, not booleans")
    if n < 0 or successes < 0 or successes > n:
        raise InputError(f"need 0 ≤ successes ≤ n, got successes={successes}, n={n}")


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (Wilson 1927), computed by statsmodels'
    ``proportion_confint(method="wilson")``.

    With p̂ = k/n and z the normal quantile,

        centre = (p̂ + z²/(2n)) / (1 + z²/n)
        half   = z / (1 + z²/n) · sqrt(p̂(1 − p̂)/n + z²/(4n²))

    and the interval is [centre − half, centre + half].

    Args:
        successes: number of successful throws k, 0 ≤ k ≤ n.
        n: number of throws. ``n = 0`` gives (0, 1): no information.
        confidence: two-sided confidence level.

    Returns:
        (lower, upper) as fractions in [0, 1].
    """
    from statsmodels.stats.proportion import proportion_confint  # pandas: ≈ 1 s to import

    _check_counts(successes, n)
    z_value(confidence)  # checks the level
    if n == 0:
        return (0.0, 1.0)
    lo, hi = proportion_confint(successes, n, alpha=1.0 - confidence, method="wilson")
    lo = 0.0 if successes == 0 else max(0.0, float(lo))
    hi = 1.0 if successes == n else min(1.0, float(hi))
    return (lo, hi)


def newcombe_difference(
    k1: int, n1: int, k2: int, n2: int, confidence: float = 0.95
) -> tuple[float, float, float]:
    """Difference p1 − p2 of two independent rates with Newcombe's hybrid score interval,
    computed by statsmodels' ``confint_proportions_2indep(method="newcomb")``.

    With (l1, u1), (l2, u2) the Wilson intervals and d = p1 − p2 (Newcombe 1998, method 10):

        lower = d − sqrt((p1 − l1)² + (u2 − p2)²)
        upper = d + sqrt((u1 − p1)² + (p2 − l2)²)

    Returns:
        (difference, lower, upper).
    """
    from statsmodels.stats.proportion import confint_proportions_2indep

    _check_counts(k1, n1)
    _check_counts(k2, n2)
    z_value(confidence)
    if n1 == 0 or n2 == 0:
        raise InputError("a rate difference needs at least one throw in each group")
    lower, upper = confint_proportions_2indep(
        k1, n1, k2, n2, method="newcomb", compare="diff", alpha=1.0 - confidence
    )
    return (k1 / n1 - k2 / n2, max(-1.0, float(lower)), min(1.0, float(upper)))


@dataclass(frozen=True)
class RateComparison:
    """Method 1 against method 2 on the same kind of throws.

    Attributes:
        difference: p1 − p2 (fraction).
        ci95: Newcombe interval of the difference.
        p_value: two-sided Fisher exact test of equal rates.
    """

    difference: float
    ci95: tuple[float, float]
    p_value: float


def compare_rates(k1: int, n1: int, k2: int, n2: int) -> RateComparison:
    """Compare two success rates: difference, its Newcombe 95 % interval, Fisher's p-value."""
    d, lo, hi = newcombe_difference(k1, n1, k2, n2)
    table = [[k1, n1 - k1], [k2, n2 - k2]]
    p = float(sps.fisher_exact(table, alternative="two-sided")[1])
    return RateComparison(difference=d, ci95=(lo, hi), p_value=min(1.0, p))


def mcnemar_exact(a_only: int, b_only: int) -> float:
    """McNemar's exact two-sided p-value for paired binary outcomes (McNemar 1947): ``a_only``
    throws succeeded with variant A alone, ``b_only`` with B alone; under "no difference" each
    discordant throw is a fair coin, so p = P(Binomial(a_only + b_only, ½) as extreme).
    1.0 when no throw is discordant.

    Raises:
        InputError: a negative or non-integer count.
    """
    for name, v in (("a_only", a_only), ("b_only", b_only)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise InputError(f"mcnemar_exact: {name} must be an integer ≥ 0, got {v!r}")
    n = int(a_only) + int(b_only)
    if n == 0:
        return 1.0
    return float(sps.binomtest(int(a_only), n, 0.5, alternative="two-sided").pvalue)


def mean_interval(
    values: Sequence[float] | np.ndarray, confidence: float = 0.95
) -> tuple[float | None, float | None, float | None]:
    """Mean of ``values`` with its Student-t interval.

    Returns:
        (mean, lower, upper); (None, None, None) for no values, and (mean, None, None) for one
        (no spread to estimate).
    """
    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise InputError(f"mean_interval needs a 1-D sequence, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError("mean_interval got a non-finite value")
    if x.size == 0:
        return (None, None, None)
    m = float(np.mean(x))
    if x.size == 1:
        return (m, None, None)
    sem = float(np.std(x, ddof=1)) / math.sqrt(x.size)
    t = float(sps.t.ppf(0.5 + confidence / 2.0, df=x.size - 1))
    return (m, m - t * sem, m + t * sem)
