"""Trajectory estimation (seed paper Sec. III-C): the ballistic predictor and its variants, and
the release trigger."""

from __future__ import annotations

from quadcatch.estimation.ballistic import (
    PREDICTOR_KINDS,
    BallisticPredictor,
    PredictorConfig,
    Rejection,
    make_predictor,
)
from quadcatch.estimation.throw_start import ThrowStartDetector

__all__ = [
    "PREDICTOR_KINDS",
    "BallisticPredictor",
    "PredictorConfig",
    "Rejection",
    "ThrowStartDetector",
    "make_predictor",
]
