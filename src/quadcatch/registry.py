"""Named choices with a plugin hook, defined once for every name set (catch methods, predictors,
perception modes, controller presets).

A :class:`Registry` maps names to factories. Wherever a name is accepted, an import path
``package.module:Attribute`` is accepted too: the attribute (a class, or any factory) is
imported and called without arguments — so a user's own method, predictor or locator plugs in
without touching the package.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Generic, TypeVar

from quadcatch.errors import ConfigError, InputError

T = TypeVar("T")

_IMPORT_PATH = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


def is_import_path(name: str) -> bool:
    """Whether ``name`` looks like ``package.module:Attribute`` (a user class)."""
    return bool(_IMPORT_PATH.match(name))


def load_user_class(path: str, what: str) -> Any:
    """Import ``package.module:Attribute`` and return the attribute.

    Raises:
        InputError: a malformed path, a module that cannot be imported, a missing attribute.
    """
    if not is_import_path(path):
        raise InputError(f"{what} {path!r} is not an import path like mypkg.module:MyClass")
    module_name, attr = path.split(":", 1)
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise InputError(
            f"{what} {path!r}: cannot import module {module_name!r} ({exc}); install it or add "
            "its folder to PYTHONPATH"
        ) from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise InputError(f"{what} {path!r}: module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise InputError(f"{what} {path!r} is not a class or factory")
    return obj


def instantiate(path: str, what: str) -> Any:
    """Import ``package.module:Attribute`` and call it without arguments (a class or factory).

    Raises:
        InputError: as :func:`load_user_class`, or an attribute that cannot be called without
            arguments (``os:system`` is a function that needs one — not a plugin).
    """
    obj = load_user_class(path, what)
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):  # some builtins have no signature: let the call decide
        sig = None
    if sig is not None:
        needed = [
            p.name
            for p in sig.parameters.values()
            if p.default is p.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD,
                                                   p.KEYWORD_ONLY)
        ]  # fmt: skip
        if needed:
            raise InputError(
                f"{what} {path!r} needs arguments ({', '.join(needed)}); give a class or factory "
                "that takes none"
            )
    return obj()


class Registry(Generic[T]):
    """The built-in choices of one kind by name, plus user classes by import path.

    Args:
        kind: what the names name, for messages (``"catch method"``).
        builtins: name → factory (called with the keyword arguments :meth:`create` gets).
        required: attribute names a user object must have (checked on creation).
    """

    def __init__(
        self,
        kind: str,
        builtins: Mapping[str, Callable[..., T]],
        required: tuple[str, ...] = (),
    ) -> None:
        self.kind = kind
        self._factories: dict[str, Callable[..., T]] = dict(builtins)
        self.required = required

    @property
    def names(self) -> tuple[str, ...]:
        """The built-in names, in registration order."""
        return tuple(self._factories)

    def __iter__(self) -> Iterator[str]:
        return iter(self._factories)

    def __contains__(self, name: object) -> bool:
        """A built-in name or an import path."""
        return isinstance(name, str) and (name in self._factories or is_import_path(name))

    def register(self, name: str, factory: Callable[..., T]) -> None:
        """Add a named choice (a user's, from Python)."""
        if is_import_path(name) or not name:
            raise ConfigError(f"a {self.kind} name must be a plain word, got {name!r}")
        self._factories[name] = factory

    def check(self, name: str) -> None:
        """Raise :class:`ConfigError` unless ``name`` is a built-in name or an import path."""
        if name not in self:
            raise ConfigError(
                f"unknown {self.kind} {name!r}; choose one of {', '.join(self._factories)} or "
                "give a class as pkg.module:Class"
            )

    def create(self, name: str, **kwargs: Any) -> T:
        """The object named ``name``: the built-in factory with ``kwargs``, or the user class
        at the import path, instantiated without arguments.

        Raises:
            ConfigError: an unknown name.
            InputError: a user path that cannot be imported, or whose object lacks
                :attr:`required`.
        """
        factory = self._factories.get(name)
        if factory is not None:
            return factory(**kwargs)
        self.check(name)
        obj = instantiate(name, self.kind)
        missing = [a for a in self.required if not callable(getattr(obj, a, None))]
        if missing:
            raise InputError(
                f"{self.kind} {name!r} builds an object without {', '.join(missing)}()"
            )
        return obj
