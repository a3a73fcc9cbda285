"""JSON encoding, defined once: numpy arrays and scalars as lists and numbers, tuples as lists,
and (where a record must stay valid JSON) non-finite floats as null.

* :func:`plain` — a value made of dicts, lists and Python scalars; with ``sort_keys`` the
  canonical form hashed into campaign ids, with ``nonfinite_to_none`` the form episode results
  are stored in.
* :func:`default` — the ``default=`` hook for :func:`json.dumps` (arrays, numpy scalars,
  dataclass instances).
* :func:`dumps` — one compact JSON text; NaN refused (not valid JSON).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np


def plain(value: Any, *, sort_keys: bool = False, nonfinite_to_none: bool = False) -> Any:
    """``value`` with mappings → dicts (string keys, sorted with ``sort_keys``), tuples, lists and
    arrays → lists, numpy scalars → Python numbers, paths → strings, and with
    ``nonfinite_to_none`` NaN/inf → None."""

    def conv(v: Any) -> Any:
        if isinstance(v, os.PathLike):
            return os.fspath(v)
        if isinstance(v, Mapping):
            keys = sorted(v, key=str) if sort_keys else list(v)
            return {str(k): conv(v[k]) for k in keys}
        if isinstance(v, (list, tuple)):
            return [conv(x) for x in v]
        if isinstance(v, np.ndarray):
            return [conv(x) for x in v.tolist()]
        if isinstance(v, np.generic):
            return conv(v.item())
        if nonfinite_to_none and isinstance(v, float) and not math.isfinite(v):
            return None
        return v

    return conv(value)


def default(obj: Any) -> Any:
    """:func:`json.dumps`'s ``default``: arrays → lists, numpy scalars → numbers, dataclass
    instances → dicts.

    Raises:
        TypeError: anything else (as :mod:`json` expects).
    """
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.asdict(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def dumps(obj: Any) -> str:
    """Compact JSON with numpy values converted; NaN/inf refused (:class:`ValueError`)."""
    return json.dumps(obj, default=default, allow_nan=False)
