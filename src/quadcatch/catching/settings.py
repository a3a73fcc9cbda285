"""How the pipeline catches, in one object: :class:`CatchSettings` — catch-point method,
predictor, controller preset with its overrides, closing threshold, GMM, processing time,
release trigger — turned into the pipeline's and the controller's configurations once, when it
is made.

Every path builds its pipeline from one: the simulated episode
(:class:`~quadcatch.sim.episode_config.EpisodeConfig` makes it from its flat fields), the
Gymnasium environment (through the episode), the hardware session, and ``quadcatch replay``
(from the episode log's header, which stores it whole). The command line's shared options
(``cli/_options.py``) map straight onto its fields.

The closing threshold arrives as typed — a number of seconds, ``"published"`` (the paper's
0.15 s) or ``"tuned"`` (the default controller's) — and is parsed here, once
(:func:`parse_t_thresh`); ``None`` keeps the controller preset's own.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, cast

from quadcatch.catching.controller_config import T_THRESH_PAPER_CONTROLLER_S, CatchControllerConfig
from quadcatch.catching.pipeline import PipelineConfig
from quadcatch.catching.presets import DEFAULT_CONTROLLER, T_THRESH_TUNED_S, controller_config
from quadcatch.config import coerce_kwargs, require, require_at_most, to_dict
from quadcatch.conventions import T_THRESH_PAPER_S, THROW_START_SPEED_M_S, X_OFFSET_M
from quadcatch.errors import ConfigError

#: Named closing thresholds: ``published`` — the paper's 0.15 s, found on its real robot;
#: ``tuned`` — the default controller's (:data:`~quadcatch.catching.presets.T_THRESH_TUNED_S`).
#: Not ``paper``: the ``paper`` *controller* preset closes at its own A–C-tuned
#: :data:`~quadcatch.catching.controller.T_THRESH_PAPER_CONTROLLER_S`, and one name must not
#: mean two thresholds.
T_THRESH_PRESETS: dict[str, float] = {"published": T_THRESH_PAPER_S, "tuned": T_THRESH_TUNED_S}

#: The largest closing threshold accepted [s]: a close that leads the predicted catch by more
#: than a whole throw's flight (≈ 0.45 s) closes before the object is in the air.
T_THRESH_MAX_S: float = 1.0


def parse_t_thresh(value: str | float) -> float:
    """A closing threshold from a preset name (``"published"``, ``"tuned"``) or a number [s].

    Raises:
        ConfigError: an unknown preset (``"paper"`` with the two thresholds it could mean), or
            a number that is not positive or above :data:`T_THRESH_MAX_S` (ms typed for s named).
    """
    if isinstance(value, str):
        key = value.strip().lower()
        if key in T_THRESH_PRESETS:
            return T_THRESH_PRESETS[key]
        if key == "paper":
            raise ConfigError(
                "t_thresh 'paper' is ambiguous: 'published' is the paper's 0.15 s (found on its "
                f"robot); the paper's controller (--controller paper) closes at "
                f"{T_THRESH_PAPER_CONTROLLER_S} s, its threshold tuned here on A-C"
            )
        try:
            value = float(key)
        except ValueError:
            raise ConfigError(
                f"t_thresh must be a number of seconds or one of {sorted(T_THRESH_PRESETS)}, "
                f"got {value!r}"
            ) from None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"t_thresh must be a number of seconds, got {value!r}")
    v = float(value)
    require(math.isfinite(v) and v > 0, f"t_thresh must be > 0 s, got {v!r}")
    require_at_most("t_thresh_s", v, T_THRESH_MAX_S, "longer than a throw's whole flight")
    return v


@dataclass(frozen=True)
class CatchSettings:
    """Everything that decides how the pipeline turns frames into a catch.

    Attributes:
        method: catch-point method (``plane``, ``min-distance``, ``gmm`` or ``pkg.mod:Class``).
        predictor: trajectory predictor (``paper``, ``ols``, ``known-g``, ``weighted`` or
            ``pkg.mod:Class``).
        controller: controller preset (:data:`~quadcatch.catching.presets.CONTROLLER_PRESETS`)
            or a user's preset factory as ``pkg.mod:make``.
        t_thresh_s: closing threshold: seconds, ``"published"``, ``"tuned"`` (parsed to seconds
            when made), or ``None`` for the preset's own.
        controller_overrides: :class:`~quadcatch.catching.controller_config.CatchControllerConfig`
            fields set on top of the preset (a ``t_thresh_s`` there wins over the threshold).
        gmm_path: the reach mixture for ``gmm``; ``None`` = the shipped one.
        processing_time_s: perception processing time [s]; ``None`` = the locator's median.
        arrival_offset_s: every predicted arrival handed to the controller this much late [s]
            (a sensitivity knob; 0 in every real use).
        throw_start_speed_m_s: the release trigger's speed between detections [m/s].
        throw_start_confirm_pairs: fast frame pairs in a row the trigger waits for.
        x_offset_m: the plane method's catch plane along C's x [m].
    """

    method: str = "gmm"
    predictor: str = "paper"
    controller: str = DEFAULT_CONTROLLER
    t_thresh_s: float | str | None = None
    controller_overrides: Mapping[str, Any] = field(default_factory=dict)
    gmm_path: str | None = None
    processing_time_s: float | None = None
    arrival_offset_s: float = 0.0
    throw_start_speed_m_s: float = THROW_START_SPEED_M_S
    throw_start_confirm_pairs: int = 3
    x_offset_m: float = X_OFFSET_M

    def __post_init__(self) -> None:
        t_thresh = None if self.t_thresh_s is None else parse_t_thresh(self.t_thresh_s)
        object.__setattr__(self, "t_thresh_s", t_thresh)
        require(
            isinstance(self.controller_overrides, Mapping),
            f"controller_overrides must be a table of controller settings, got "
            f"{self.controller_overrides!r}",
        )
        overrides = {  # as the controller's config has them (a JSON list is a tuple there)
            str(k): tuple(v) if isinstance(v, list) else v
            for k, v in self.controller_overrides.items()
        }
        object.__setattr__(self, "controller_overrides", overrides)
        pipeline = PipelineConfig(
            method=self.method,
            predictor=self.predictor,
            processing_time_s=self.processing_time_s,
            throw_start_speed_m_s=self.throw_start_speed_m_s,
            throw_start_confirm_pairs=self.throw_start_confirm_pairs,
            x_offset_m=self.x_offset_m,
            gmm_path=self.gmm_path,
            arrival_offset_s=self.arrival_offset_s,
        )
        ccfg = controller_config(self.controller, **dict(self.controller_overrides))
        if t_thresh is not None and "t_thresh_s" not in self.controller_overrides:
            ccfg = dataclasses.replace(ccfg, t_thresh_s=t_thresh)
        object.__setattr__(self, "_pipeline", pipeline)
        object.__setattr__(self, "_controller", ccfg)

    @property
    def pipeline(self) -> PipelineConfig:
        """The pipeline's configuration (made once, with these settings)."""
        return cast(PipelineConfig, self.__dict__["_pipeline"])

    @property
    def controller_config(self) -> CatchControllerConfig:
        """The controller's configuration: the preset, the overrides, the threshold in effect."""
        return cast(CatchControllerConfig, self.__dict__["_controller"])

    @property
    def t_thresh_value_s(self) -> float:
        """The closing threshold in effect [s]."""
        return float(self.controller_config.t_thresh_s)

    def to_dict(self) -> dict[str, Any]:
        """The settings as JSON-able values (the episode log's header stores them whole)."""
        return to_dict(self)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> CatchSettings:
        """Settings from a mapping of their fields (a log header's, a TOML table's): unknown
        keys and wrong types raise :class:`~quadcatch.errors.ConfigError` naming them."""
        return cls(**coerce_kwargs(cls, data, prefix="catch."))
