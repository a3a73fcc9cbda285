"""A systematic search for the closing strategy's parameters: Optuna's TPE sampler over a few
physically meaningful knobs of
:class:`~quadcatch.catching.controller_config.CatchControllerConfig`, on the training objects
A–C only, paired throws, the calibrated contact ensemble.

Each trial is a controller configuration (:func:`overrides`); it is scored by its successes on
the same throws — ``throws_per_object`` campaign seeds (:func:`throw_seeds` of the search seed)
thrown at each of A, B, C, or each object its own (``independent_objects``), each caught once
per arrival offset (``arrival_offsets_ms``: a search for a wide timing window) — run in two
stages: the first half of the throws, then, unless the
trial is already clearly worse than the best full one, the rest (Optuna's trial pruning). The
study lives in an SQLite file, so a search resumes where it stopped; :func:`summarize` writes
the versioned record (every trial, the best parameters, the episodes spent).

The parameters and their ranges (:data:`SPACE`):

=================== =================== ===========================================================
name                range               what it sets
=================== =================== ===========================================================
``kp_open``         800–4000 N/m (log)  Cartesian stiffness while the feet wait and track
``zeta_open``       0.4–1.2             its damping ratio (K_d = 2 ζ √(K_p m), m = 0.45 kg: a
                                        front foot's effective mass,
                                        ``contact_bench.foot_effective_mass_kg``)
``kp_closed_xz``    400–4000 N/m (log)  stiffness along x and z once closed (resisting the box's
                                        momentum along its path)
``zeta_closed``     0.2–1.2             its damping ratio
``kp_closed_y``     800–5000 N/m (log)  the lateral squeeze stiffness
``kd_closed_y``     2–40 N s/m          lateral damping once closed
``t_thresh``        0.015–0.045 s       the close command's lead on the predicted catch time
``y_opened``        0.09–0.16 m         the open feet's lateral half-gap
``dz_closed``       −0.03–0.03 m        offset of the closed feet's height from the catch point
=================== =================== ===========================================================

The feet approach each new target at 1 m/s at most and the front legs' weight is compensated
(both were found first, by hand: the same success at a third of the power).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadcatch.config import require
from quadcatch.conventions import TRAINING_OBJECTS
from quadcatch.errors import ArtifactError, ConfigError, InputError
from quadcatch.experiments.backends import BackendConfig, open_executor
from quadcatch.experiments.campaign import WORKER_ENV, throw_seeds
from quadcatch.experiments.stats import wilson_interval

#: The effective mass a damping ratio refers to [kg] (a Go1 front foot, laterally 0.42 kg,
#: along x 0.55 kg, along z 0.30 kg: ``contact_bench.foot_effective_mass_kg``).
FOOT_MASS_KG = 0.45
#: The feet's fastest approach to a new target while open [m/s].
APPROACH_SPEED_M_S = 1.0


@dataclass(frozen=True)
class Param:
    name: str
    low: float
    high: float
    log: bool = False


SPACE: tuple[Param, ...] = (
    Param("kp_open", 800.0, 4000.0, log=True),
    Param("zeta_open", 0.4, 1.2),
    Param("kp_closed_xz", 400.0, 4000.0, log=True),
    Param("zeta_closed", 0.2, 1.2),
    Param("kp_closed_y", 800.0, 5000.0, log=True),
    Param("kd_closed_y", 2.0, 40.0),
    Param("t_thresh", 0.015, 0.045),
    Param("y_opened", 0.09, 0.16),
    Param("dz_closed", -0.03, 0.03),
)


def overrides(params: dict[str, float]) -> dict[str, Any]:
    """The :class:`CatchControllerConfig` fields (on top of the ``squeeze`` preset) of a point of
    :data:`SPACE`."""
    missing = [p.name for p in SPACE if p.name not in params]
    if missing:
        raise ConfigError(f"strategy parameters missing: {', '.join(missing)}")

    def kd(kp: float, zeta: float) -> float:
        return 2.0 * zeta * math.sqrt(kp * FOOT_MASS_KG)

    kxz, kdxz = params["kp_closed_xz"], kd(params["kp_closed_xz"], params["zeta_closed"])
    return {
        "kp_n_m": params["kp_open"],
        "kd_n_s_m": kd(params["kp_open"], params["zeta_open"]),
        "kp_closed_n_m": [kxz, params["kp_closed_y"], kxz],
        "kd_closed_n_s_m": [kdxz, params["kd_closed_y"], kdxz],
        "t_thresh_s": params["t_thresh"],
        "y_opened_m": params["y_opened"],
        "closed_offset_C_m": [0.0, 0.0, params["dz_closed"]],
        "approach_speed_m_s": APPROACH_SPEED_M_S,
        "gravity_compensation": True,
    }


def shipped_params() -> dict[str, float]:
    """The shipped ``catch`` strategy's point of :data:`SPACE` (its record's ``chosen`` trial)."""
    from quadcatch.catching.presets import CATCH_STRATEGY_PATH, catch_strategy_record

    params = catch_strategy_record(CATCH_STRATEGY_PATH, "chosen", "params")
    try:
        return {p.name: float(params[p.name]) for p in SPACE}  # type: ignore[index]
    except (KeyError, TypeError, ValueError) as exc:
        raise ArtifactError(
            f"the catch strategy's chosen parameters in {CATCH_STRATEGY_PATH} lack {exc!r}"
        ) from None


def _episode(job: tuple[str, int, dict[str, Any], dict[str, Any]]) -> tuple[bool, str | None]:
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    obj, seed, over, episode = job
    cfg = EpisodeConfig.from_mapping({**episode, "object_name": obj, "controller_overrides": over})
    r = run_episode(cfg, seed)
    return bool(r.success), r.reason


@dataclass
class SearchConfig:
    """What a search runs.

    Attributes:
        trials: trials in all (a resumed study counts the ones it has).
        throws_per_object: paired throws per object and trial (half in each stage).
        seed: search seed: throws are ``throw_seeds(seed, throws_per_object)``; the sampler's
            seed too.
        objects: training objects (never D).
        episode: further :class:`EpisodeConfig` settings (method, perception...).
        prune_margin: a trial stops after its first stage when its rate there is below the best
            full trial's by more than this.
        workers: processes.
        arrival_offsets_ms: every throw is caught once with each of these offsets of the
            predicted arrival handed to the controller (``EpisodeConfig.arrival_offset_s``) and
            a trial scores its mean success over them: ``(0,)`` scores the tuned timing only;
            ``(-10, 0, 10)`` the timing window the catch issue asks for.
        independent_objects: each object its own throws (``throw_seeds(seed, n · objects)``
            split in turn) instead of the same n throws for every object — n · objects
            independent draws of orientation, spin and contact rather than n.
        start_params: a point of :data:`SPACE` enqueued as the first trial (e.g. the shipped
            strategy's, so that the search starts from it and scores it on its own throws).
    """

    trials: int = 60
    throws_per_object: int = 20
    seed: int = 1900
    objects: tuple[str, ...] = TRAINING_OBJECTS
    episode: dict[str, Any] | None = None
    prune_margin: float = 0.15
    workers: int = 2
    arrival_offsets_ms: tuple[float, ...] = (0.0,)
    independent_objects: bool = False
    start_params: dict[str, float] | None = None

    def __post_init__(self) -> None:
        require(self.trials >= 1, f"trials must be ≥ 1, got {self.trials}")
        require(
            self.throws_per_object >= 2 and self.throws_per_object % 2 == 0,
            f"throws_per_object must be an even number ≥ 2, got {self.throws_per_object}",
        )
        bad = [o for o in self.objects if o not in TRAINING_OBJECTS]
        if bad:
            raise InputError(
                f"the strategy is tuned on the training objects {', '.join(TRAINING_OBJECTS)} "
                f"only; {', '.join(bad)} refused (D is the test object)"
            )
        require(self.workers >= 1, f"workers must be ≥ 1, got {self.workers}")
        offs = tuple(self.arrival_offsets_ms)
        require(
            len(offs) >= 1 and all(math.isfinite(o) and abs(o) <= 100.0 for o in offs),
            f"arrival_offsets_ms must be one or more offsets within ±100 ms, got {offs!r}",
        )
        if self.start_params is not None:
            names = {p.name: p for p in SPACE}
            bad = sorted(set(self.start_params) ^ set(names))
            require(not bad, f"start_params must give exactly the SPACE's parameters: {bad}")
            for k, v in self.start_params.items():
                q = names[k]
                require(
                    q.low <= float(v) <= q.high,
                    f"start_params {k} = {v} lies outside its range [{q.low}, {q.high}]",
                )

    def stage_throws(self) -> tuple[dict[str, list[int]], dict[str, list[int]]]:
        """Per object, the throw seeds of the two stages (the first half, then the rest)."""
        n, half = self.throws_per_object, self.throws_per_object // 2
        k = len(self.objects)
        seeds = throw_seeds(self.seed, n * k if self.independent_objects else n)
        own = {
            o: seeds[i * n : (i + 1) * n] if self.independent_objects else seeds
            for i, o in enumerate(self.objects)
        }
        return ({o: s[:half] for o, s in own.items()}, {o: s[half:] for o, s in own.items()})


def search(
    cfg: SearchConfig,
    storage_path: Path,
    progress: Callable[[str], None] | None = None,
    backend: BackendConfig | None = None,
) -> Any:
    """Run (or resume) the study in ``storage_path`` (SQLite); returns the Optuna study.

    ``backend`` runs the episodes (default ``cfg.workers`` local processes; ``ray`` for a
    cluster); only this process talks to the study's database."""
    import optuna

    stages = cfg.stage_throws()
    episode = dict(cfg.episode or {})
    episodes = [{**episode, "arrival_offset_s": o * 1e-3} for o in cfg.arrival_offsets_ms]
    storage_path.parent.mkdir(parents=True, exist_ok=True)
    study = optuna.create_study(
        study_name="catch-strategy",
        storage=f"sqlite:///{storage_path}",
        direction="maximize",
        sampler=optuna.samplers.TPESampler(seed=cfg.seed, n_startup_trials=12),
        load_if_exists=True,
    )
    if cfg.start_params is not None and not study.trials:
        study.enqueue_trial(dict(cfg.start_params))
    backend = backend if backend is not None else BackendConfig("local", cfg.workers)
    pool = open_executor(backend, env=WORKER_ENV, start_method="fork")
    run_all: Callable[[Any, Any], Any] = map if pool is None else pool.map
    try:

        def objective(trial: optuna.Trial) -> float:
            params = {p.name: trial.suggest_float(p.name, p.low, p.high, log=p.log) for p in SPACE}
            over = overrides(params)
            ok = n = 0
            reasons: dict[str, int] = {}
            for stage, stage_seeds in enumerate(stages):
                jobs = [
                    (o, s, over, ep) for o in cfg.objects for s in stage_seeds[o] for ep in episodes
                ]
                for success, reason in run_all(_episode, jobs):
                    ok += int(success)
                    n += 1
                    if reason is not None:
                        reasons[reason] = reasons.get(reason, 0) + 1
                trial.set_user_attr("successes", ok)
                trial.set_user_attr("episodes", n)
                trial.set_user_attr("reasons", reasons)
                full = [
                    t.value
                    for t in study.get_trials(deepcopy=False)
                    if t.state == optuna.trial.TrialState.COMPLETE and t.value is not None
                ]
                if stage == 0 and full and ok / n < max(full) - cfg.prune_margin:
                    raise optuna.TrialPruned()
            return ok / n

        # an enqueued start point waits in the study until it runs: not yet a trial done
        waiting = optuna.trial.TrialState.WAITING
        done = sum(t.state != waiting for t in study.trials)
        for _ in range(max(0, cfg.trials - done)):
            study.optimize(objective, n_trials=1)
            if progress is not None:
                t = study.trials[-1]
                progress(
                    f"trial {t.number}: {t.state.name.lower()} "
                    f"{t.user_attrs.get('successes')}/{t.user_attrs.get('episodes')}"
                    f"; best {study.best_value:.3f} (trial {study.best_trial.number})"
                )
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    return study


def summarize(study: Any, cfg: SearchConfig) -> dict[str, Any]:
    """The versioned record of a search: settings, every trial, the best one."""
    trials = []
    episodes = 0
    for t in study.trials:
        n = int(t.user_attrs.get("episodes", 0))
        k = int(t.user_attrs.get("successes", 0))
        episodes += n
        trials.append(
            {
                "number": t.number,
                "state": t.state.name.lower(),
                "params": t.params,
                "successes": k,
                "episodes": n,
                "ci95": list(wilson_interval(k, n)) if n else None,
                "reasons": t.user_attrs.get("reasons", {}),
            }
        )
    best = study.best_trial
    return {
        "search": {
            "sampler": "optuna TPESampler (seeded), 12 random start-up trials",
            "seed": cfg.seed,
            "throws_per_object": cfg.throws_per_object,
            "objects": list(cfg.objects),
            "episode": cfg.episode or {},
            "prune_margin": cfg.prune_margin,
            "arrival_offsets_ms": list(cfg.arrival_offsets_ms),
            "independent_objects": cfg.independent_objects,
            "start_params": cfg.start_params,
            "space": [p.__dict__ for p in SPACE],
            "fixed": {"approach_speed_m_s": APPROACH_SPEED_M_S, "gravity_compensation": True},
            "episodes_spent": episodes,
        },
        "trials": trials,
        "best": {
            "number": best.number,
            "params": best.params,
            "overrides": overrides(best.params),
            "successes": int(best.user_attrs["successes"]),
            "episodes": int(best.user_attrs["episodes"]),
        },
    }


def write_summary(summary: dict[str, Any], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")


def seeds_disjoint(a: int, b: int, n: int) -> bool:
    """Whether two campaign seeds' first ``n`` throws share no per-throw seed."""
    return not set(throw_seeds(a, n)) & set(throw_seeds(b, n))


__all__: Sequence[str] = (
    "SPACE",
    "SearchConfig",
    "overrides",
    "search",
    "seeds_disjoint",
    "shipped_params",
    "summarize",
    "write_summary",
)
