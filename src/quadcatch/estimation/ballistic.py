"""The ballistic predictors' names where they have always been importable from; the predictors
themselves are :mod:`quadcatch.estimation.predictors` (one class per fit)."""

from __future__ import annotations

from quadcatch.estimation.predictors import (
    PREDICTOR_KINDS,
    PREDICTORS,
    BallisticPredictor,
    KnownGPredictor,
    OlsPredictor,
    PaperPredictor,
    PredictorConfig,
    Rejection,
    WeightedPredictor,
    chi2_quantile_999,
    make_predictor,
)

__all__ = [
    "PREDICTORS",
    "PREDICTOR_KINDS",
    "BallisticPredictor",
    "KnownGPredictor",
    "OlsPredictor",
    "PaperPredictor",
    "PredictorConfig",
    "Rejection",
    "WeightedPredictor",
    "chi2_quantile_999",
    "make_predictor",
]
