"""The ballistic predictors (seed paper Sec. III-C), one class each under one base.

Model (no drag), time ``τ = t − t0`` from the first accepted point::

    x(τ) = a_x τ + b_x,   y(τ) = a_y τ + b_y,   z(τ) = a_z τ² + b_z τ + c_z      (a_z ≈ −g/2)

* ``paper`` — :class:`PaperPredictor` (``closed_form``): the paper's normal equations, λ pulling
  a_z towards −g/2;
* ``ols`` — :class:`OlsPredictor` (``closed_form``): the same with λ = 0;
* ``known-g`` — :class:`KnownGPredictor` (``closed_form``): a_z = −g/2 exactly;
* ``weighted`` — :class:`WeightedPredictor` (``weighted``): the measurements' covariances, a prior
  on a_z, carried by recursive least squares.

The common part — the running sums, the points kept, the outlier gate and its re-examination,
the queries — is :class:`BallisticPredictor` (``base``); its settings :class:`PredictorConfig`
(``config``). :func:`make_predictor` makes one by name (or a user's class by import path).
"""

from __future__ import annotations

import functools
from dataclasses import replace

from quadcatch.config import from_mapping
from quadcatch.errors import ConfigError
from quadcatch.estimation.predictors.base import BallisticPredictor
from quadcatch.estimation.predictors.closed_form import (
    ClosedFormPredictor,
    KnownGPredictor,
    OlsPredictor,
    PaperPredictor,
)
from quadcatch.estimation.predictors.config import (
    PREDICTOR_KINDS,
    PredictorConfig,
    chi2_quantile_999,
)
from quadcatch.estimation.predictors.points import Rejection
from quadcatch.estimation.predictors.weighted import WeightedPredictor
from quadcatch.estimation.protocols import Predictor
from quadcatch.registry import Registry

__all__ = [
    "PREDICTORS",
    "PREDICTOR_KINDS",
    "BallisticPredictor",
    "ClosedFormPredictor",
    "KnownGPredictor",
    "OlsPredictor",
    "PaperPredictor",
    "PredictorConfig",
    "Rejection",
    "WeightedPredictor",
    "chi2_quantile_999",
    "make_predictor",
]


def _builtin_predictor(kind: str, **overrides: object) -> BallisticPredictor:
    cfg = from_mapping(PredictorConfig, {"kind": kind, **overrides})  # unknown keys named
    if kind == "ols":
        cfg = replace(cfg, ridge_lambda=0.0)
    return BallisticPredictor.by_kind[cfg.kind](cfg)


#: The predictors by name (:data:`PREDICTOR_KINDS`), and a user's by import path
#: (``pkg.module:Class``, instantiated without arguments; see
#: :class:`~quadcatch.estimation.protocols.Predictor`).
PREDICTORS: Registry[Predictor] = Registry(
    "predictor",
    {k: functools.partial(_builtin_predictor, k) for k in PREDICTOR_KINDS},
    required=("update", "position", "coefficients"),
)


def make_predictor(name: str = "paper", **overrides: object) -> Predictor:
    """A predictor of kind ``name`` (``paper``, ``ols``, ``known-g``, ``weighted``) with
    :class:`PredictorConfig` ``overrides``, or a user class by import path.

    Raises:
        ConfigError: an unknown name, or overrides for a user class.
    """
    if name not in PREDICTOR_KINDS and overrides:
        raise ConfigError(
            f"predictor {name!r}: settings {sorted(overrides)} apply to the built-in kinds only"
        )
    return PREDICTORS.create(name, **overrides)
