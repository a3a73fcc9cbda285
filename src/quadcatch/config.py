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
    """``value`` ≤ ``hi``, a physical or practical bound (``why`` says which)."""
    require(value <= hi, f"{name} must be ≤ {hi:g} ({why}), got {value!r}")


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
    kwargs = {k: _coerce(prefix + k, hints[k], v) for k, v in data.items()}
    return cls(**kwargs)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing or malformed file raises :class:`ConfigError`."""
    p = Path(path)
    try:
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
    except IsADirectoryError:
        raise ConfigError(f"config file {p} is a folder; give a .toml file") from None
    except OSError as exc:
        raise ConfigError(f"config file {p} cannot be read ({exc.strerror})") from None


def to_dict(cfg: Any) -> dict[str, Any]:
    """A JSON-friendly dict of a (nested) config dataclass."""
    out = dataclasses.asdict(cfg)
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in out.items()}
