"""Catching (seed paper Sec. III-D): catch-point selection, the reach mixture, and — in their
own modules — the controller and the pipeline."""

from __future__ import annotations

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.catching.selection import (
    METHODS,
    CatchTarget,
    GmmMaxLikelihood,
    MinDistanceToCenter,
    PlaneIntersection,
    SearchHorizon,
    make_selector,
)

__all__ = [
    "METHODS",
    "CatchTarget",
    "GmmMaxLikelihood",
    "MinDistanceToCenter",
    "PlaneIntersection",
    "ReachGmm",
    "SearchHorizon",
    "make_selector",
]
