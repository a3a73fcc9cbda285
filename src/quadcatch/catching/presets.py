"""Named controller configurations: the ``paper``, ``squeeze``, ``catch`` (read from the strategy
search's versioned record) and ``width`` presets, each with the closing threshold tuned for it.
The control law itself is :mod:`quadcatch.catching.controller`; the named thresholds and the
parser of a ``--t-thresh`` value are :mod:`quadcatch.catching.settings`'."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path

from quadcatch.catching.controller_config import T_THRESH_PAPER_CONTROLLER_S, CatchControllerConfig
from quadcatch.conventions import KP_CARTESIAN_N_M
from quadcatch.errors import ArtifactError, ConfigError
from quadcatch.registry import instantiate, is_import_path

#: The closing threshold of the ``squeeze`` controller (late, fast, stiff lateral close), found
#: the same way on the earlier soft contact (the sweep and its commands: docs/catching.md).
T_THRESH_SQUEEZE_S: float = 0.03

#: Named controller configurations (``EpisodeConfig.controller``, ``--controller``). ``paper``:
#: the seed paper's law as written (Sec. III-D2) — one Cartesian PD, the gap stepped from
#: ``y_opened`` to ``y_closed`` at ``t_thresh``, the same gains before and after closing.
#: ``squeeze``: the same PD until closing; then the feet close late (``t_thresh`` 0.03 s) and fast
#: with a lateral stiffness of 1500 N/m (x and z keep the paper's 400 N/m), towards the paper's
#: ``y_closed = 0.01`` m — the feet meet the box's sides when its centre is between them and
#: squeeze at once, instead of being in its way (early) or closing on it too softly to stop it
#: (the paper's gains close in ≈ 100 ms and reach the box with a gap of ≈ 11 cm). Torques stay
#: clamped to the Go1's limits. Each preset carries the threshold tuned for it on A–C.
CONTROLLER_PRESETS: dict[str, dict[str, object]] = {
    "paper": {"t_thresh_s": T_THRESH_PAPER_CONTROLLER_S},
    "squeeze": {
        "kp_closed_n_m": (KP_CARTESIAN_N_M, 1500.0, KP_CARTESIAN_N_M),
        "t_thresh_s": T_THRESH_SQUEEZE_S,
    },
}

#: The strategy search's record (``quadcatch tune strategy``; docs/catching.md): the ``catch``
#: preset's settings and where they came from.
CATCH_STRATEGY_PATH: Path = Path(__file__).with_name("assets") / "catch_strategy.json"


def catch_strategy_record(path: Path = CATCH_STRATEGY_PATH, *keys: str) -> object:
    """The entry at ``keys`` (e.g. ``"overrides"``, or ``"chosen", "params"``) of the strategy
    search's record.

    Raises:
        ArtifactError: the file is missing or malformed, or has no such entry.
    """
    try:
        value: object = json.loads(path.read_text(encoding="utf-8"))
        for key in keys:
            value = value[key]  # type: ignore[index]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ArtifactError(
            f"the catch strategy's settings {path} are missing or malformed ({exc!r}); restore "
            "the file from the repository or run `quadcatch tune strategy`"
        ) from None
    return value


def _catch_preset(path: Path = CATCH_STRATEGY_PATH) -> dict[str, object]:
    """``squeeze`` with the searched overrides (lists become tuples, as the config has them)."""
    over = catch_strategy_record(path, "overrides")
    if not isinstance(over, dict):
        raise ArtifactError(f"the catch strategy's overrides in {path} must be a JSON object")
    return {
        **CONTROLLER_PRESETS["squeeze"],
        **{k: tuple(v) if isinstance(v, list) else v for k, v in over.items()},
    }


#: ``catch``: the closing strategy designed for the calibrated contact (docs/catching.md) —
#: stiff, critically damped-ish Cartesian tracking so that the feet are where the catch point is
#: when the box arrives (the paper's 400 N/m, ζ ≈ 0.3 left them 1–3 cm behind a target that moves
#: in the last frames, and the box popped over or under them), a narrower opening and a later
#: close, stiff x/z once closed against the box's momentum, the front legs' weight compensated
#: and the open feet's approach to each new target limited to 1 m/s (a third of the power at the
#: same success); its numbers from the Optuna search on A–C (:data:`CATCH_STRATEGY_PATH`).
CONTROLLER_PRESETS["catch"] = _catch_preset()

#: ``width``: ``catch`` with the object's measured width (perception's detection box at its depth,
#: :attr:`~quadcatch.perception.measurement.Measurement.half_width_m`): the open feet wait
#: ``open_margin_m`` outside the object's faces instead of at a fixed ±0.109 m, and close when the
#: predicted contact (the legs' closing response: dead time + travel / speed) reaches the predicted
#: arrival (``contact_lead_s`` 0) — the same rule for every width, where a fixed threshold closes
#: late on a narrow object. Margin and lead from a 3 × 3 grid on A–C (docs/catching-research.md "The
#: measured width"). Without a measured width it is ``catch``. The open feet glide to a far target
#: by a deadline (60 ms before the predicted arrival, at least 1 m/s, at most 3 m/s). How it came
#: to be, and the relaxed hold it does not have: docs/catching-research.md, "The hold and the
#: deadline glide"; docs/results-log.md.
CONTROLLER_PRESETS["width"] = {
    **CONTROLLER_PRESETS["catch"],
    "open_margin_m": 0.02,
    "contact_lead_s": 0.0,
    "approach_deadline_s": 0.06,
}

#: The controller used when none is named (``EpisodeConfig.controller``, ``--controller``):
#: ``width``, whose first contact does not depend on the object's width where ``catch``'s does
#: (docs/catching-research.md, "A close that does not depend on the width").
DEFAULT_CONTROLLER: str = "width"

#: The closing threshold of the default controller (:data:`DEFAULT_CONTROLLER`), also the
#: ``"tuned"`` threshold of :func:`quadcatch.catching.settings.parse_t_thresh`.
T_THRESH_TUNED_S: float = float(CONTROLLER_PRESETS[DEFAULT_CONTROLLER]["t_thresh_s"])  # type: ignore[arg-type]


def tuned_t_thresh_s(name: str) -> float:
    """The closing threshold tuned for the named controller preset [s]."""
    return float(controller_config(name).t_thresh_s)


def controller_config(name: str, **overrides: object) -> CatchControllerConfig:
    """The :class:`CatchControllerConfig` of a named preset (:data:`CONTROLLER_PRESETS`), with
    ``overrides`` (e.g. ``t_thresh_s``) on top.

    Raises:
        ConfigError: an unknown preset name, or an override that is not a field (or has the
            wrong type).
    """
    key = str(name).strip().lower()
    if is_import_path(str(name)):
        obj = instantiate(str(name), "controller preset")
        if isinstance(obj, CatchControllerConfig):
            base: dict[str, object] = dataclasses.asdict(obj)
        elif isinstance(obj, Mapping):
            base = dict(obj)
        else:
            raise ConfigError(
                f"controller preset {name!r} must return a CatchControllerConfig or a mapping of "
                f"its fields, got {type(obj).__name__}"
            )
        return CatchControllerConfig.from_mapping({**base, **overrides})
    if key not in CONTROLLER_PRESETS:
        raise ConfigError(
            f"unknown controller {name!r}; choose one of {', '.join(sorted(CONTROLLER_PRESETS))} "
            "or give a factory as pkg.module:make_preset"
        )
    kwargs: dict[str, object] = {**CONTROLLER_PRESETS[key], **overrides}
    return CatchControllerConfig.from_mapping(kwargs)


def is_controller(name: str) -> bool:
    """A preset name of :data:`CONTROLLER_PRESETS` or an import path to a user's preset (a
    factory returning a :class:`CatchControllerConfig` or a mapping of its fields)."""
    return str(name).strip().lower() in CONTROLLER_PRESETS or is_import_path(str(name))
