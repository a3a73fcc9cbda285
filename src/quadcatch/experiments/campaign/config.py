"""A campaign's configuration (:class:`CampaignConfig`, hashed into the campaign id), the
validation of its methods and aims, the physics identity of the default episode function, and
the per-throw seeds (:func:`throw_seed`)."""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from quadcatch import jsonio
from quadcatch.config import nonfinite_entries, require
from quadcatch.conventions import OBJECTS, PERCEPTION_MODES
from quadcatch.errors import ConfigError
from quadcatch.experiments.campaign._constants import (
    BUILTIN_METHODS,
    DEFAULT_EPISODE_FN,
    MAX_THROWS,
)
from quadcatch.registry import is_import_path, load_user_class
from quadcatch.robot.aim import check_aim
from quadcatch.seeds import campaign_throw_seed


# --- configuration ----------------------------------------------------------------------------
def load_object(path: str, *, what: str = "object") -> Any:
    """Import ``package.module:Attribute`` (attribute may be dotted) and return it — the same
    loader the pipeline uses for user methods and predictors
    (:func:`quadcatch.registry.load_user_class`).

    Raises:
        InputError: the path is malformed, the module cannot be imported or lacks the attribute.
    """
    return load_user_class(path, what)


def _check_method(name: str, simulated: bool) -> None:
    """A built-in method or a user class by import path; for the simulated episode (the default
    episode function) the class is built once and must have ``.select(prediction, t_now_s)``."""
    if name in BUILTIN_METHODS:
        return
    if is_import_path(name):
        if simulated:
            from quadcatch.catching.selection import SELECTORS

            SELECTORS.create(name)
        else:
            require(
                callable(load_object(name, what="method")),
                f"method {name!r} is not a class or callable",
            )
        return
    raise ConfigError(
        f"unknown method {name!r} in methods; choose from {', '.join(BUILTIN_METHODS)} or give "
        "a user class by import path like mypkg.module:MyMethod"
    )


def _check_episode_fn(path: str) -> None:
    fn = load_object(path, what="episode_fn")
    try:
        inspect.signature(fn).bind(None, 0)
    except TypeError:
        raise ConfigError(
            f"episode_fn {path!r} must take (config, seed) and return the throw's record dict"
        ) from None
    except ValueError:  # no signature to inspect (a builtin): the first call decides
        pass


@dataclass(frozen=True)
class CampaignConfig:
    """What a campaign runs. Everything here is part of the campaign's identity (its hash).

    Attributes:
        methods: catch-point methods (paper Sec. III-D): ``plane``, ``min-distance``, ``gmm``, or
            user classes by import path ``mypkg.module:MyMethod``.
        aim: aim preset (``center``, ``low``, ``left``, ``right``, ``up``) or ``x,y,z`` in C [m].
        throws: throws per method (paper Table I: 50).
        seed: campaign seed S; throw i uses :func:`throw_seed` (S, i).
        object_name: thrown object A–D (paper: D for testing).
        perception: ``yolo`` (rendered frames + the shipped detector) or ``oracle``.
        predictor: trajectory predictor name or user class by import path; None = the episode's
            default (the paper's ridge-regularised least squares).
        episode: further episode settings (a TOML ``[episode]`` table), passed to the episode
            function verbatim: e.g. camera latency, sensor noise scale, actuator delay.
        episode_fn: the episode function by import path, ``(config, seed) -> dict``.
    """

    methods: tuple[str, ...] = BUILTIN_METHODS
    aim: str = "center"
    throws: int = 50
    seed: int = 0
    object_name: str = "D"
    perception: str = "yolo"
    predictor: str | None = None
    episode: Mapping[str, Any] = field(default_factory=dict)
    episode_fn: str = DEFAULT_EPISODE_FN

    def __post_init__(self) -> None:
        require(len(self.methods) > 0, "methods must name at least one method")
        require(
            len(set(self.methods)) == len(self.methods),
            f"methods must not repeat, got {', '.join(self.methods)}",
        )
        for m in self.methods:
            _check_method(m, simulated=self.episode_fn == DEFAULT_EPISODE_FN)
        check_aim(self.aim)
        require(
            isinstance(self.throws, int) and not isinstance(self.throws, bool) and self.throws >= 1,
            f"throws must be an integer ≥ 1, got {self.throws!r}",
        )
        require(
            self.throws <= MAX_THROWS,
            f"throws must be ≤ {MAX_THROWS} per method (split a bigger study into campaigns), "
            f"got {self.throws}",
        )
        require(
            isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0,
            f"seed must be an integer ≥ 0, got {self.seed!r}",
        )
        require(
            self.object_name in OBJECTS,
            f"unknown object {self.object_name!r}; choose from {', '.join(OBJECTS)}",
        )
        require(
            self.perception in PERCEPTION_MODES or is_import_path(self.perception),
            f"unknown perception {self.perception!r}; choose from {', '.join(PERCEPTION_MODES)} "
            "or a locator class as pkg.module:MyLocator",
        )
        if self.predictor is not None and is_import_path(self.predictor):
            load_object(self.predictor, what="predictor")
        require(isinstance(self.episode, Mapping), "episode must be a table of settings")
        bad = nonfinite_entries(self.episode)
        require(
            not bad,
            "; ".join(f"[episode] {k} = {v}: must be a finite number" for k, v in bad[:3]),
        )
        try:
            json.dumps(_canonical_json(self.episode), allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"episode settings must be plain TOML/JSON values: {exc}") from None
        require(
            is_import_path(self.episode_fn),
            f"episode_fn {self.episode_fn!r} is not an import path like mypkg.module:function",
        )
        if self.episode_fn != DEFAULT_EPISODE_FN:
            _check_episode_fn(self.episode_fn)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form written to the manifest (and hashed into the campaign id), with the
        episode function's physics identity (:func:`physics_identity`)."""
        return {
            "methods": list(self.methods),
            "aim": self.aim,
            "throws": self.throws,
            "seed": self.seed,
            "object_name": self.object_name,
            "perception": self.perception,
            "predictor": self.predictor,
            "episode": _canonical_json(self.episode),
            "episode_fn": self.episode_fn,
            "physics": physics_identity(self),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CampaignConfig:
        """Inverse of :meth:`to_dict`; unknown keys are named."""
        known = {f.name for f in dataclasses.fields(cls)}
        data = {k: v for k, v in data.items() if k != "physics"}  # derived, see to_dict
        unknown = sorted(set(data) - known)
        require(
            not unknown,
            f"unknown campaign key(s) {', '.join(unknown)}; valid: {', '.join(sorted(known))}",
        )
        kwargs = dict(data)
        if "methods" in kwargs:
            methods = kwargs["methods"]
            if isinstance(methods, str):
                methods = [m.strip() for m in methods.split(",") if m.strip()]
            kwargs["methods"] = tuple(methods)
        return cls(**kwargs)

    @property
    def campaign_id(self) -> str:
        """sha256 (first 16 hex digits) of the canonical configuration."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def episode_config(self, method: str) -> dict[str, Any]:
        """The mapping handed to the episode function for one method."""
        cfg: dict[str, Any] = {
            "method": method,
            "aim": self.aim,
            "object_name": self.object_name,
            "perception": self.perception,
        }
        if self.predictor is not None:
            cfg["predictor"] = self.predictor
        cfg.update(_canonical_json(self.episode))
        return cfg


def physics_identity(config: CampaignConfig) -> dict[str, Any]:
    """What the default episode function's physics and controller are for this campaign
    (:func:`quadcatch.sim.episode_world.physics_identity`: physics step, contact model and ranges,
    solver options, actuator model, the controller preset's contents); empty for a user's
    episode function. Part of the campaign id, so a resume never mixes old and new physics."""
    if config.episode_fn != DEFAULT_EPISODE_FN:
        return {}
    from quadcatch.sim.episode_config import EpisodeConfig
    from quadcatch.sim.episode_world import physics_identity as episode_physics

    cfg = EpisodeConfig.from_mapping(config.episode_config(config.methods[0]))
    return dict(_canonical_json(episode_physics(cfg)))


# --- seeds ------------------------------------------------------------------------------------
def _canonical_json(value: Any) -> Any:
    """The canonical form hashed into campaign ids (sorted keys, lists, Python numbers)."""
    return jsonio.plain(value, sort_keys=True)


throw_seed = campaign_throw_seed


def throw_seeds(seed: int, n: int) -> list[int]:
    """Per-throw seeds of throws 0 … n−1 (:func:`throw_seed`)."""
    return [throw_seed(seed, i) for i in range(n)]
