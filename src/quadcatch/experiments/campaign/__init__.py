"""Catch campaigns: many throws per method, reproducible, resumable and parallel (paper Sec. IV).

A campaign runs every method of :attr:`CampaignConfig.methods` on the same ``throws`` throws.
Throw ``i`` gets the per-throw seed :func:`throw_seed` ``(seed, i)`` — the ``i``-th child of
``numpy.random.SeedSequence(seed)`` — so every method sees the same throw, adding throws never
changes the earlier ones, and ``quadcatch catch --seed <per-throw seed>`` replays one exactly.

Output folder (``out``):

* ``manifest.json`` — schema, the effective configuration and its hash (the campaign id),
  package version, git revision, library versions, the per-throw seeds and the sha256 of every
  model file (ONNX detector, GMM, stand-up artifact) the episodes may read.
* ``results.jsonl`` — one JSON line per (throw, method), appended and fsync'ed as soon as the
  episode ends. A ``kill -9`` can only leave a truncated last line; resuming drops it and runs
  exactly the missing (throw, method) pairs — none lost, none repeated.
* ``summary.json`` / ``summary.md`` — the Table I-like summary, recomputed from the JSON lines.

Re-running with the same ``out`` resumes; a different configuration or different model files
are refused (:class:`~quadcatch.errors.ConfigError`), and a corrupt or foreign results file is
reported (:class:`~quadcatch.errors.DataError` with its line), never overwritten.

Episodes are run by an *episode function* ``(config: Mapping, seed: int) -> Mapping`` named by
import path (:attr:`CampaignConfig.episode_fn`); the default, :func:`simulate_episode`, is the
MuJoCo episode of :mod:`quadcatch.sim.episode`. With ``workers > 1`` the episodes run in spawned
processes (each its own rendering context, one BLAS/OpenMP/ONNX Runtime/Mesa thread each); the
records are identical to a serial run's except for their wall-clock fields.

The parts: :mod:`.config` (the configuration, its id, the per-throw seeds), :mod:`.episode_fn`
(the default episode function), :mod:`.manifest` (manifest, model files, the folder lock),
:mod:`.results` (the JSON-lines store), :mod:`.runner` (serial and parallel execution),
:mod:`.summary` (the summary and its markdown).
"""

from __future__ import annotations

from quadcatch.conventions import PERCEPTION_MODES
from quadcatch.experiments.campaign._constants import (
    BUILTIN_METHODS,
    DEFAULT_EPISODE_FN,
    LOCK_NAME,
    MANIFEST_NAME,
    MANIFEST_SCHEMA,
    MAX_THROWS,
    RESULTS_NAME,
    SUMMARY_JSON_NAME,
    SUMMARY_MD_NAME,
    WORKER_ENV,
    EpisodeFn,
)
from quadcatch.experiments.campaign.config import (
    CampaignConfig,
    is_import_path,
    load_object,
    physics_identity,
    throw_seed,
    throw_seeds,
)
from quadcatch.experiments.campaign.episode_fn import simulate_episode, validate_sim_config
from quadcatch.experiments.campaign.manifest import build_manifest, git_revision, model_files
from quadcatch.experiments.campaign.results import dump_line, read_results
from quadcatch.experiments.campaign.runner import (
    CampaignResult,
    EpisodeFailed,
    campaign_executor,
    replay_command,
    run_campaign,
    worker_pool,
)
from quadcatch.experiments.campaign.summary import summarize, summary_markdown

__all__ = [
    "BUILTIN_METHODS",
    "DEFAULT_EPISODE_FN",
    "LOCK_NAME",
    "MANIFEST_NAME",
    "MANIFEST_SCHEMA",
    "MAX_THROWS",
    "PERCEPTION_MODES",
    "RESULTS_NAME",
    "SUMMARY_JSON_NAME",
    "SUMMARY_MD_NAME",
    "WORKER_ENV",
    "CampaignConfig",
    "CampaignResult",
    "EpisodeFailed",
    "EpisodeFn",
    "build_manifest",
    "campaign_executor",
    "dump_line",
    "git_revision",
    "is_import_path",
    "load_object",
    "model_files",
    "physics_identity",
    "read_results",
    "replay_command",
    "run_campaign",
    "simulate_episode",
    "summarize",
    "summary_markdown",
    "throw_seed",
    "throw_seeds",
    "validate_sim_config",
    "worker_pool",
]
