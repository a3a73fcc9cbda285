"""``quadcatch reproduce``: every study of :mod:`quadcatch.experiments.studies` into one folder,
with a markdown report of the tables and figures (paper Sec. IV, Table I, Figs. 5–6).

Layout of ``out``::

    report.md            the report (tables, comparisons, figures, the command that made it)
    report.json          every campaign's summary, machine-readable
    figures/*.png        Table I bars, success curves, Fig. 5, Fig. 6
    <study>/<campaign>/  one campaign folder each (manifest.json, results.jsonl, summary.*)

Each campaign folder is resumable on its own (:func:`~quadcatch.experiments.campaign.run_campaign`),
so an interrupted ``reproduce`` continues where it stopped when run again with the same options.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from quadcatch import __version__
from quadcatch.config import require
from quadcatch.conventions import THROW_STYLES
from quadcatch.experiments import figures
from quadcatch.experiments.backends import BackendConfig
from quadcatch.experiments.campaign import (
    BUILTIN_METHODS,
    DEFAULT_EPISODE_FN,
    PERCEPTION_MODES,
    campaign_executor,
    git_revision,
    run_campaign,
    validate_sim_config,
)
from quadcatch.experiments.paper_figures import figure5, figure6
from quadcatch.experiments.stats import compare_rates
from quadcatch.experiments.studies import ALL_STUDIES, Study, make_study
from quadcatch.fileio import atomic_write_text, folder_lock

log = logging.getLogger(__name__)

__all__ = [
    "ReproduceConfig",
    "ReproduceResult",
    "campaign_dir",
    "paper_figures",
    "reproduce",
    "study_markdown",
]


@dataclass(frozen=True)
class ReproduceConfig:
    """What ``quadcatch reproduce`` runs.

    Attributes:
        quick: the small version of every study (CI).
        seed: the seed every campaign shares.
        perception: ``yolo`` or ``oracle``.
        workers: processes per campaign (or the CPUs of a private Ray instance).
        backend: ``local`` or ``ray`` (:mod:`quadcatch.experiments.backends`).
        ray_address: with ``ray``, an existing cluster (None: a private instance).
        studies: which presets (default: all).
        methods: methods compared.
        throws: throws per method and campaign, overriding every preset's.
        throw_style: the throw style of every campaign (``[episode] throw_style``; None = the
            episode's default, ``lab``).
        episode_fn: the episode function (None = the simulator).
        extra_figures: Fig. 5 and Fig. 6 (they need the simulator and the shipped GMM).
    """

    quick: bool = False
    seed: int = 0
    perception: str = "yolo"
    workers: int = 1
    backend: str = "local"
    ray_address: str | None = None
    studies: tuple[str, ...] = ALL_STUDIES
    methods: tuple[str, ...] = BUILTIN_METHODS
    throws: int | None = None
    throw_style: str | None = None
    episode_fn: str | None = None
    extra_figures: bool = True

    def make_studies(self) -> list[Study]:
        """The studies this configuration runs, in order (every campaign with ``throw_style``
        in its episode settings when one is given)."""
        return [
            make_study(
                n,
                quick=self.quick,
                seed=self.seed,
                perception=self.perception,
                methods=self.methods,
                throws=self.throws,
                episode=None if self.throw_style is None else {"throw_style": self.throw_style},
                episode_fn=self.episode_fn,
            )
            for n in self.studies
        ]

    def __post_init__(self) -> None:
        require(
            self.perception in PERCEPTION_MODES,
            f"unknown perception {self.perception!r}; choose from {', '.join(PERCEPTION_MODES)}",
        )
        unknown = [s for s in self.studies if s not in ALL_STUDIES]
        require(
            not unknown,
            f"unknown stud(y/ies) {', '.join(unknown)}; choose from {', '.join(ALL_STUDIES)}",
        )
        require(len(self.studies) > 0, "studies must name at least one study")
        require(self.workers >= 1, f"workers must be ≥ 1, got {self.workers}")
        require(
            self.throw_style is None or self.throw_style in THROW_STYLES,
            f"unknown throw style {self.throw_style!r}; choose one of {', '.join(THROW_STYLES)}",
        )
        self.backend_config()  # checks backend and ray_address

    def backend_config(self) -> BackendConfig:
        """Where the throws run."""
        return BackendConfig(self.backend, self.workers, self.ray_address)


@dataclass
class ReproduceResult:
    """Where the report is, and every campaign summary by study and campaign name."""

    out: Path
    report_md: Path
    summaries: dict[str, dict[str, dict[str, Any]]] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    wall_s: float = 0.0


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.0f}"


def _rate_cell(s: Mapping[str, Any]) -> str:
    return (
        f"{_pct(s['success_rate'])} ({_pct(s['ci95'][0])}–{_pct(s['ci95'][1])}) "
        f"[{s['successes']}/{s['n']}]"
    )


def study_markdown(study: Study, summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """One study's table: a row per campaign, a column per method (success % (95 % CI)
    [caught/thrown]), then mean power rows for the paper's Table I shape."""
    methods = list(next(iter(summaries.values()))["methods"])
    first = "value" if study.x_label else "throws"
    lines = [f"| {first} | " + " | ".join(methods) + " |", "|---|" + "---|" * len(methods)]
    for c in study.campaigns:
        ms = summaries[c.name]["methods"]
        label = c.label if study.x_label else f"{c.label}: success [%] (95 % CI)"
        lines.append(f"| {label} | " + " | ".join(_rate_cell(ms[m]) for m in methods) + " |")
        if study.x_label:
            continue
        for key, what in (("mean_power_w", "mechanical"), ("mean_power_elec_w", "electrical")):
            cells = ["–" if ms[m].get(key) is None else f"{ms[m][key]:.2f}" for m in methods]
            lines.append(f"| {c.label}: mean {what} power [W] | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def comparison_markdown(summary: Mapping[str, Any], reference: str = "gmm") -> str:
    """``reference`` against every other method: difference of success rates with its Newcombe
    95 % interval and Fisher's exact p-value."""
    ms = summary["methods"]
    if reference not in ms:
        return ""
    r = ms[reference]
    rows = []
    for m, s in ms.items():
        if m == reference or not s["n"] or not r["n"]:
            continue
        c = compare_rates(r["successes"], r["n"], s["successes"], s["n"])
        rows.append(
            f"| {reference} − {m} | {100 * c.difference:+.0f} | "
            f"{100 * c.ci95[0]:+.0f} to {100 * c.ci95[1]:+.0f} | {c.p_value:.3g} |"
        )
    if not rows:
        return ""
    return "\n".join(
        ["| comparison | difference [points] | 95 % CI | Fisher p |", "|---|---|---|---|", *rows]
    )


def _study_figure(study: Study, summaries: Mapping[str, Mapping[str, Any]], fig_dir: Path) -> Path:
    if study.x_label is None:
        groups = {c.label: summaries[c.name]["methods"] for c in study.campaigns}
        return figures.plot_table(fig_dir / f"{study.name}.png", groups, title=study.title)
    curves: dict[str, list[tuple[float, Mapping[str, Any]]]] = {}
    for c in study.campaigns:
        curves.setdefault(c.series or "", []).append(
            (float(c.x if c.x is not None else 0.0), summaries[c.name]["methods"])
        )
    # a campaign at the default value (e.g. the centre aim) is the shared point of every series
    for c in study.campaigns:
        if study.default_x is not None and c.x == study.default_x:
            for series, pts in curves.items():
                if series != (c.series or "") and all(x != c.x for x, _ in pts):
                    pts.append((float(c.x), summaries[c.name]["methods"]))
    return figures.plot_success_curves(
        fig_dir / f"{study.name}.png",
        curves,
        x_label=study.x_label,
        default_x=study.default_x,
        title=study.title,
    )


def _run_studies(
    studies: list[Study],
    out: Path,
    cfg: ReproduceConfig,
    pool: Any,
    progress: bool,
    fig_dir: Path,
    result: ReproduceResult,
    sections: list[str],
) -> None:
    """Run every campaign of every study (sharing ``pool``), draw each study's figure and
    append its report section."""
    for study in studies:
        sums: dict[str, dict[str, Any]] = {}
        for c in study.campaigns:
            log.info("reproduce: %s / %s", study.name, c.label)
            res = run_campaign(
                c.config,
                campaign_dir(out, study.name, c.name),
                workers=cfg.workers,
                progress=progress,
                executor=pool,
            )
            sums[c.name] = res.summary
        result.summaries[study.name] = sums
        fig = _study_figure(study, sums, fig_dir)
        result.figures.append(fig)
        n_throws = sorted({c.config.throws for c in study.campaigns})
        part = [
            f"## {study.title}",
            "",
            f"{'/'.join(map(str, n_throws))} throws per method and campaign, object "
            f"{study.campaigns[0].config.object_name}, perception {cfg.perception}, seed "
            f"{cfg.seed}; success % (Wilson 95 % CI) [caught/thrown].",
            "",
            study_markdown(study, sums),
            "",
        ]
        if study.name in ("table1", "low"):
            comp = comparison_markdown(next(iter(sums.values())))
            if comp:
                part += [comp, ""]
        part += [f"![{study.title}](figures/{fig.name})", ""]
        sections.append("\n".join(part))


def reproduce(
    out: str | Path,
    cfg: ReproduceConfig,
    *,
    progress: bool = True,
    command: str | None = None,
    extra_figures: Callable[[Path, ReproduceConfig], list[tuple[str, Path, str]]] | None = None,
) -> ReproduceResult:
    """Run every study of ``cfg`` into ``out`` and write ``report.md`` / ``report.json``.

    Args:
        out: output folder; an interrupted run resumes (campaign by campaign).
        cfg: what to run.
        progress: progress bars on stderr.
        command: the command line to print in the report.
        extra_figures: makes Fig. 5 / Fig. 6 into the figures folder and returns (title, path,
            caption) for each; default :func:`paper_figures` when ``cfg.extra_figures``.

    Returns:
        The :class:`ReproduceResult`.
    """
    studies = _checked_studies(cfg)  # every campaign's settings, before the folder is made
    with folder_lock(out, what="reproduce run"):
        return _reproduce(Path(out), cfg, studies, progress, command, extra_figures)


def _checked_studies(cfg: ReproduceConfig) -> list[Study]:
    """The studies of ``cfg`` (:meth:`ReproduceConfig.make_studies`), each campaign's
    configuration checked (methods, aims, episode settings, and for the simulated episode its GMM
    and detector model there)."""
    studies = cfg.make_studies()
    if (cfg.episode_fn or DEFAULT_EPISODE_FN) == DEFAULT_EPISODE_FN:
        for study in studies:
            for c in study.campaigns:
                for m in c.config.methods:
                    validate_sim_config(c.config.episode_config(m))
    return studies


def _reproduce(
    out: Path,
    cfg: ReproduceConfig,
    studies: list[Study],
    progress: bool,
    command: str | None,
    extra_figures: Callable[[Path, ReproduceConfig], list[tuple[str, Path, str]]] | None,
) -> ReproduceResult:
    t0 = time.perf_counter()
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    result = ReproduceResult(out=out, report_md=out / "report.md")
    sections: list[str] = []
    episode_fn = cfg.episode_fn or DEFAULT_EPISODE_FN
    pool = campaign_executor(cfg.backend_config(), episode_fn)
    try:
        _run_studies(studies, out, cfg, pool, progress, fig_dir, result, sections)
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    if cfg.extra_figures:
        maker = extra_figures if extra_figures is not None else paper_figures
        for title, path, caption in maker(fig_dir, cfg):
            result.figures.append(path)
            sections.append(f"## {title}\n\n{caption}\n\n![{title}](figures/{path.name})\n")
    result.wall_s = time.perf_counter() - t0
    header = [
        "# quadcatch reproduction report",
        "",
        f"- command: `{command or 'quadcatch reproduce'}`",
        f"- quadcatch {__version__}, git {git_revision() or 'unknown'}, "
        f"{datetime.now(UTC).isoformat(timespec='seconds')}",
        f"- perception {cfg.perception}, seed {cfg.seed}, {'quick' if cfg.quick else 'full'} "
        f"studies, {cfg.backend_config().describe()}, {result.wall_s:.0f} s wall time",
        "- every rate is a fraction of throws with its Wilson 95 % interval; power is averaged "
        "over successful catches only (paper Table I); each campaign folder holds its "
        "manifest (configuration, seeds, model hashes) and per-throw JSON lines",
        "",
    ]
    atomic_write_text(result.report_md, "\n".join(header + sections))
    (out / "report.json").write_text(
        json.dumps(
            {
                "config": {
                    **cfg.__dict__,
                    "studies": list(cfg.studies),
                    "methods": list(cfg.methods),
                },
                "summaries": result.summaries,
                "wall_s": result.wall_s,
            },
            indent=2,
        )
        + "\n"
    )
    return result


def campaign_dir(out: str | Path, study: str, campaign: str) -> Path:
    """The folder of one campaign of a study inside a reproduce folder."""
    safe = "".join(ch if ch.isalnum() or ch in "-_.=+" else "_" for ch in campaign)
    return Path(out) / study / safe


def paper_figures(fig_dir: Path, cfg: ReproduceConfig) -> list[tuple[str, Path, str]]:
    """Fig. 5 (prediction from the first 3 vs all observations of one throw) and Fig. 6 (the
    demonstrations and the reach GMM)."""
    return [figure5(fig_dir, seed=cfg.seed, perception=cfg.perception), figure6(fig_dir)]
