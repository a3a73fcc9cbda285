"""Finding the closing threshold t_thresh the way the seed paper did: by experiment on the
training objects (Sec. III-D2: "Through experimentation, the optimal time threshold was
determined to be t_thresh = 0.15 s"; Sec. IV: objects A, B and C were used for tuning it, D
never).

:func:`sweep_t_thresh` runs the same throws (paired seeds: throw i of object k has the same seed
for every threshold) at each candidate threshold and counts successes; :func:`best_t_thresh`
picks the threshold with the highest success rate, ties broken by the higher Wilson lower bound,
then by the middle of the tied plateau (robust to timing errors on both sides).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from quadcatch.config import milli_hint, require
from quadcatch.conventions import OBJECTS, TRAINING_OBJECTS
from quadcatch.errors import ConfigError
from quadcatch.experiments.backends import BackendConfig, open_executor
from quadcatch.experiments.campaign import WORKER_ENV
from quadcatch.experiments.stats import wilson_interval
from quadcatch.seeds import sweep_throw_seed


@dataclass(frozen=True)
class SweepRow:
    """One threshold's outcome over all throws."""

    t_thresh_s: float
    n: int
    successes: int
    success_rate: float
    ci95: tuple[float, float]
    per_object: dict[str, list[int]]  # object → [successes, n]
    reasons: dict[str, int]


@dataclass(frozen=True)
class SweepResult:
    rows: list[SweepRow]
    best_t_thresh_s: float
    settings: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return {
            "best_t_thresh_s": self.best_t_thresh_s,
            "settings": self.settings,
            "rows": [dataclasses.asdict(r) for r in self.rows],
        }


def check_objects(objects: Sequence[str]) -> tuple[str, ...]:
    """Tuning objects: A–C only (the paper never tunes on the test object D)."""
    out = tuple(objects)
    require(len(out) > 0, "give at least one object to tune on")
    for o in out:
        require(o in OBJECTS, f"unknown object {o!r}; tune on {', '.join(TRAINING_OBJECTS)}")
        if o not in TRAINING_OBJECTS:
            raise ConfigError(
                f"object {o!r} is the held-out test object: nothing is ever tuned on it; tune on "
                f"{', '.join(TRAINING_OBJECTS)}"
            )
    return out


def check_sweep(
    values_s: Sequence[float],
    *,
    throws_per_object: int,
    objects: Sequence[str] = TRAINING_OBJECTS,
    episode: dict[str, Any] | None = None,
) -> tuple[tuple[str, ...], list[float], dict[str, Any]]:
    """Check a sweep's settings before anything runs or is written: the objects (A–C), the
    thresholds, and every episode it would run as a valid configuration whose GMM and detector
    are present (:func:`~quadcatch.experiments.campaign.episode_fn.validate_sim_config`).

    Returns:
        ``(objects, thresholds [s] as floats, the episode settings as a new dict)``, checked.

    Raises:
        ConfigError (an :class:`~quadcatch.errors.InputError`): the first setting that is wrong.
    """
    from quadcatch.experiments.campaign.episode_fn import validate_sim_config

    objs = check_objects(objects)
    vals = [float(v) for v in values_s]
    require(len(vals) > 0 and all(v > 0 and math.isfinite(v) for v in vals),
            f"t_thresh values must be positive numbers of seconds, got {values_s!r}")  # fmt: skip
    require(throws_per_object >= 1, "throws_per_object must be ≥ 1")
    base = dict(episode or {})
    for key in ("t_thresh_s", "object_name"):
        if key in base:
            raise ConfigError(f"episode setting {key!r} is set by the sweep itself")
    for v in vals:
        for obj in objs:
            validate_sim_config({**base, "t_thresh_s": v, "object_name": obj})
    return objs, vals, base


def sweep_t_thresh(
    values_s: Sequence[float],
    *,
    throws_per_object: int,
    seed: int,
    objects: Sequence[str] = TRAINING_OBJECTS,
    episode: dict[str, Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: BackendConfig | None = None,
) -> SweepResult:
    """Success rate against t_thresh on the training objects.

    Args:
        values_s: candidate thresholds [s].
        throws_per_object: throws per object and threshold.
        seed: sweep seed (per-throw seeds from :func:`quadcatch.seeds.sweep_throw_seed`).
        objects: training objects (A–C; D is refused).
        episode: further :class:`~quadcatch.sim.episode.EpisodeConfig` fields (method, aim,
            perception, latency…).
        progress: called with (done, total) after every episode.
        backend: where the episodes run (default: serially here; local workers or Ray give
            the same rows).
    """
    objs, vals, base = check_sweep(
        values_s, throws_per_object=throws_per_object, objects=objects, episode=episode
    )
    total = len(vals) * len(objs) * throws_per_object
    jobs = [
        ({**base, "t_thresh_s": v, "object_name": obj}, sweep_throw_seed(seed, oi, i))
        for v in vals
        for oi, obj in enumerate(objs)
        for i in range(throws_per_object)
    ]
    pool = open_executor(backend or BackendConfig(), env=WORKER_ENV)
    outcomes: list[tuple[bool, str | None]] = []
    try:
        for out in map(_sweep_episode, jobs) if pool is None else pool.map(_sweep_episode, jobs):
            outcomes.append(out)
            if progress is not None:
                progress(len(outcomes), total)
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    rows = []
    per_value = len(objs) * throws_per_object
    for vi, v in enumerate(vals):
        chunk = outcomes[vi * per_value : (vi + 1) * per_value]
        reasons: dict[str, int] = {}
        per: dict[str, list[int]] = {}
        for oi, obj in enumerate(objs):
            part = chunk[oi * throws_per_object : (oi + 1) * throws_per_object]
            per[obj] = [sum(ok for ok, _ in part), throws_per_object]
            for _, reason in part:
                if reason is not None:
                    reasons[reason] = reasons.get(reason, 0) + 1
        k_all = sum(k for k, _ in per.values())
        n = per_value
        rows.append(SweepRow(v, n, k_all, k_all / n, wilson_interval(k_all, n), per, reasons))
    settings = {
        "values_s": vals,
        "throws_per_object": throws_per_object,
        "seed": seed,
        "objects": list(objs),
        "episode": base,
    }
    return SweepResult(rows, best_t_thresh(rows), settings)


def _sweep_episode(job: tuple[dict[str, Any], int]) -> tuple[bool, str | None]:
    """One throw of the sweep (a worker's task): (success, failure reason)."""
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    r = run_episode(EpisodeConfig.from_mapping(job[0]), job[1])
    return bool(r.success), r.reason


def best_t_thresh(rows: Sequence[SweepRow]) -> float:
    """Highest success rate; ties → higher Wilson lower bound; then the middle of the plateau."""
    require(len(rows) > 0, "no sweep rows")
    top = max(r.success_rate for r in rows)
    tied = [r for r in rows if r.success_rate == top]
    lo = max(r.ci95[0] for r in tied)
    tied = sorted((r for r in tied if r.ci95[0] == lo), key=lambda r: r.t_thresh_s)
    return tied[(len(tied) - 1) // 2].t_thresh_s


#: the most thresholds one sweep tries, and the range a closing threshold lives in [s]
MAX_SWEEP_VALUES = 200
T_THRESH_RANGE_S = (0.0, 1.0)


def parse_values(text: str) -> list[float]:
    """``"0.05:0.16:0.01"`` (start:stop:step, stop included) or ``"0.08,0.1,0.12"`` [s]: finite,
    in (0, 1] s (a throw's flight is ≈ 0.5 s), at most :data:`MAX_SWEEP_VALUES` of them.

    Raises:
        ConfigError: a malformed list or range, a value outside (0, 1] s, an empty sweep or one
            of more than :data:`MAX_SWEEP_VALUES` values.
    """
    form = "t_thresh values must look like 0.05:0.16:0.01 or 0.08,0.1,0.12"
    try:
        if ":" in text:
            a, b, c = (float(x) for x in text.split(":"))
            require(
                all(math.isfinite(v) for v in (a, b, c)) and c > 0 and b >= a,
                f"{form}: start:stop:step needs finite numbers, step > 0 and stop ≥ start, got "
                f"{text!r}",
            )
            n = math.floor((b - a) / c + 1e-9) + 1
            require(
                n <= MAX_SWEEP_VALUES,
                f"{text!r} is {n} thresholds; a sweep tries at most {MAX_SWEEP_VALUES} — use a "
                "larger step",
            )
            values = [round(a + i * c, 6) for i in range(n)]
        else:
            values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigError(f"{form}, got {text!r}") from None
    require(len(values) > 0, f"{form}; got no value in {text!r}")
    require(len(values) <= MAX_SWEEP_VALUES, f"at most {MAX_SWEEP_VALUES} thresholds per sweep")
    lo, hi = T_THRESH_RANGE_S
    bad = [v for v in values if not (math.isfinite(v) and lo < v <= hi)]
    require(
        not bad,
        f"t_thresh values must be in ({lo:g}, {hi:g}] s, got {bad[:3]}"
        + (milli_hint(bad[0], lo, hi, "s") if bad else ""),
    )
    return values


def plot_sweep(result: SweepResult, path: str, *, paper_s: float = 0.15) -> None:
    """Success rate (Wilson 95 % band) against t_thresh, the paper's value and ours marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [r.t_thresh_s for r in result.rows]
    y = [r.success_rate for r in result.rows]
    lo = [r.ci95[0] for r in result.rows]
    hi = [r.ci95[1] for r in result.rows]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.fill_between(x, lo, hi, alpha=0.25, label="Wilson 95 %")
    ax.plot(x, y, "o-", label="success rate")
    ax.axvline(result.best_t_thresh_s, color="g", ls="--",
               label=f"chosen {result.best_t_thresh_s:.3f} s")  # fmt: skip
    ax.axvline(paper_s, color="r", ls=":", label=f"paper {paper_s:.2f} s")
    ax.set_xlabel("t_thresh [s]")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.02)
    objs = ",".join(result.settings["objects"])
    ax.set_title(f"closing threshold sweep, objects {objs}, "
                 f"n={result.rows[0].n} per point")  # fmt: skip
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
