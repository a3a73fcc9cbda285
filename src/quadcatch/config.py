"""Frozen dataclass configs: loading from TOML/dicts with every unknown or mistyped key named.

Each component owns one frozen dataclass with the paper's defaults and units in its field names,
validated in ``__post_init__`` (raise :class:`~quadcatch.errors.ConfigError`). Change one with
:func:`dataclasses.replace`; build one from a mapping with :func:`from_mapping`; a whole file of
sections with :func:`load_toml`.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from quadcatch.errors import ConfigError

T = TypeVar("T")


def require(condition: bool, message: str) -> None:
    """Raise :class:`ConfigError` with ``message`` unless ``condition`` holds (no ``assert`` on
    user input)."""
    if not condition:
        raise ConfigError(message)


def require_positive(name: str, value: float) -> None:
    """``value`` is a finite number > 0."""
    require(_finite(value) and value > 0, f"{name} must be a finite number > 0, got {value!r}")


def require_non_negative(name: str, value: float) -> None:
    """``value`` is a finite number ≥ 0."""
    require(_finite(value) and value >= 0, f"{name} must be a finite number ≥ 0, got {value!r}")


def require_at_most(name: str, value: float, hi: float, why: str) -> None:
    """``value`` ≤ ``hi``, a physical or practical bound (``why`` says which); a value that
    fits once divided by 1000 is named as the likely unit mistake (:func:`milli_hint`)."""
    unit = unit_of(name)
    require(
        value <= hi,
        f"{name} must be ≤ {hi:g}{_u(unit)} ({why}), got {value!r}{_u(unit)}"
        + milli_hint(value, None, hi, unit),
    )


def require_in_range(name: str, value: float, lo: float, hi: float, why: str) -> None:
    """``value`` is finite and in [lo, hi] (``why``: what the bounds stand for), with the likely
    unit mistake named (:func:`milli_hint`)."""
    unit = unit_of(name)
    require(
        _finite(value) and lo <= value <= hi,
        f"{name} must be in {lo:g} … {hi:g}{_u(unit)} ({why}), got {value!r}{_u(unit)}"
        + (milli_hint(value, lo, hi, unit) if _finite(value) else ""),
    )


#: the unit a field's name ends in (``t_thresh_s`` → s); the thousandths a user may type instead
_UNIT_SUFFIXES = (("_m_s", "m/s"), ("_ms", "ms"), ("_deg", "°"), ("_s", "s"), ("_m", "m"))
_MILLI = {"s": "ms", "m": "mm", "m/s": "mm/s"}


def unit_of(name: str) -> str:
    """The SI unit in a field's name (``_s`` s, ``_m`` m, ``_m_s`` m/s, ``_deg`` °, ``_ms``
    ms); ``""`` when it has none."""
    for suffix, unit in _UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return ""


def _u(unit: str) -> str:
    return f" {unit}" if unit and unit != "°" else unit


def milli_hint(value: float, lo: float | None, hi: float | None, unit: str) -> str:
    """``" — did you mean 0.021 s (21 ms)?"`` when ``value`` lies outside [lo, hi] but its
    thousandth lies inside, for a quantity in seconds, metres or m/s: the milli-unit typed for
    the SI one (``--t-thresh 21``, a position of 215 for 0.215 m); ``""`` otherwise."""
    milli = _MILLI.get(unit)
    if milli is None or not _finite(value):
        return ""
    inside = (lo is None or lo <= value) and (hi is None or value <= hi)
    v = value / 1000.0
    if inside or not ((lo is None or lo <= v) and (hi is None or v <= hi)):
        return ""
    return f" — did you mean {v:g} {unit} ({value:g} {milli})?"


def require_point_near(name: str, p_C_m: Any, max_m: float, why: str) -> None:
    """A point in C [m] lies within ``max_m`` of C's origin (``why``: what lies beyond); a
    point whose thousandth would (millimetres typed for metres) is named with its metres."""
    v = [float(x) for x in p_C_m]
    d = math.hypot(*v)
    if d <= max_m:
        return
    text = ",".join(f"{x:g}" for x in v)
    hint = ""
    if d / 1000.0 <= max_m:
        hint = f" — did you mean {','.join(f'{x / 1000:g}' for x in v)} m ({text} mm)?"
    raise ConfigError(
        f"{name} {text} lies {d:.3g} m from the catch frame's origin; it must be within "
        f"{max_m:g} m ({why}){hint}"
    )


def nonfinite_entries(value: Any, prefix: str = "") -> list[tuple[str, float]]:
    """``(key path, value)`` of every NaN or ±inf number in a nested mapping/list (a TOML table
    may hold ``nan`` and ``inf``), e.g. ``[("actuator_delay_s", nan)]``."""
    out: list[tuple[str, float]] = []
    if isinstance(value, Mapping):
        for k, v in value.items():
            out += nonfinite_entries(v, f"{prefix}{k}.")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            out += nonfinite_entries(v, f"{prefix.rstrip('.')}[{i}].")
    elif isinstance(value, float) and not math.isfinite(value):
        out.append((prefix.rstrip("."), value))
    return out


def _finite(value: Any) -> bool:
    try:
        return math.isfinite(value)
    except TypeError:
        return False


def _coerce(name: str, tp: Any, value: Any) -> Any:
    origin = typing.get_origin(tp)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name}: expected true/false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name}: expected a string, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(name, args[0], v) for v in value)
        if len(args) != len(value):
            raise ConfigError(f"{name}: expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(name, a, v) for a, v in zip(args, value, strict=True))
    if origin in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        for a in members:
            try:
                return _coerce(name, a, value)
            except ConfigError:
                continue
        raise ConfigError(f"{name}: {value!r} matches none of {members}")
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{name}: expected a table, got {value!r}")
        return from_mapping(tp, value, prefix=f"{name}.")
    return value


def from_mapping(cls: type[T], data: Mapping[str, Any], *, prefix: str = "") -> T:
    """Build the frozen dataclass ``cls`` from ``data``; unknown keys and wrong types raise
    :class:`ConfigError` naming the key and the valid ones."""
    return cls(**coerce_kwargs(cls, data, prefix=prefix))


def coerce_kwargs(cls: type, data: Mapping[str, Any], *, prefix: str = "") -> dict[str, Any]:
    """The keyword arguments of the dataclass ``cls`` from ``data``, each coerced to its field's
    type (lists to tuples, ints to floats, nested tables to their dataclasses); unknown keys and
    wrong types raise :class:`ConfigError` naming the key and the valid ones. A config class
    builds itself from them (``cls(**coerce_kwargs(cls, data))``), so the call stays in its
    own module."""
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(
            f"unknown key(s) {', '.join(prefix + k for k in unknown)} for {cls.__name__}; "
            f"valid keys: {', '.join(sorted(fields))}"
        )
    hints = typing.get_type_hints(cls)
    return {k: _coerce(prefix + k, hints[k], v) for k, v in data.items()}


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing or malformed file raises :class:`ConfigError`."""
    p = Path(path)
    try:
        if p.exists() and not p.is_file():  # a FIFO would block the read, a device never end it
            kind = "a folder" if p.is_dir() else "not a regular file (a FIFO or a device)"
            raise ConfigError(f"config file {p} is {kind}; give a .toml file")
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {p} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {p} is not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(
            f"config file {p} is not text (TOML is UTF-8); give a .toml file"
        ) from None
    except OSError as exc:  # a name too long (even for exists()), permission denied, …
        raise ConfigError(f"config file {p} cannot be read ({exc.strerror})") from None


def to_dict(cfg: Any) -> dict[str, Any]:
    """A JSON-friendly dict of a (nested) config dataclass."""
    out = dataclasses.asdict(cfg)
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in out.items()}
