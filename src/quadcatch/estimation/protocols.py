"""What the catching pipeline needs from a trajectory predictor and a release trigger — the
typed doors a user's own (``--predictor pkg.module:Class``) comes in through."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt


class Predictor(Protocol):
    """A trajectory predictor (:class:`~quadcatch.estimation.ballistic.BallisticPredictor` is
    one): fed measured points in C, it says whether each was used, when it is ready, and the
    fitted polynomial ``r(τ) = P2 τ² + P1 τ + P0`` (τ from :attr:`t0`)."""

    @property
    def ready(self) -> bool: ...

    @property
    def t0(self) -> float: ...

    @property
    def n_used(self) -> int: ...

    def update(
        self, t_s: float, p_C_m: npt.ArrayLike, cov: npt.ArrayLike | None = None
    ) -> bool: ...

    def position(self, t_s: float) -> np.ndarray: ...

    def coefficients(self) -> dict[str, list[float]]: ...


class MeasuredPoint(Protocol):
    """What a predictor reads of a measurement (:class:`~quadcatch.perception.measurement.
    Measurement` has it): valid or not, its capture time, the point and its covariance in C."""

    @property
    def ok(self) -> bool: ...

    t_capture_s: float
    p_C_m: np.ndarray | None
    cov_C_m2: np.ndarray | None


@runtime_checkable
class ThrowStart(Protocol):
    """The release trigger (:class:`~quadcatch.estimation.throw_start.ThrowStartDetector`):
    fed measured points, it returns True once the throw has started."""

    def update(self, t_s: float, p_C_m: npt.ArrayLike) -> bool: ...
