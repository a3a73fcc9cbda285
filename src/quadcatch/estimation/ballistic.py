"""The ballistic predictors' names where they have always been importable from; the predictors
themselves are :mod:`quadcatch.estimation.predictors` (one class per fit), whose ``__all__``
this module shares."""

from __future__ import annotations

from quadcatch.estimation.predictors import *  # noqa: F403 - the same public names
from quadcatch.estimation.predictors import __all__ as __all__
