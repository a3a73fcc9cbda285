"""``quadcatch reproduce`` — every experiment of the paper's Sec. IV and the sensitivity studies
into one folder with a markdown report (:mod:`quadcatch.experiments.report`)."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json, show_progress
from quadcatch.cli._options import THROW_STYLE_HELP, add_option
from quadcatch.experiments.campaign import (
    BUILTIN_METHODS,
    MANIFEST_NAME,
)
from quadcatch.experiments.report import ReproduceConfig, reproduce
from quadcatch.experiments.studies import ALL_STUDIES


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce",
        help="run Table I, the low throws, the limits, the sweeps and the figures into a report",
        description=(
            "Run every study (Table I, low throws, workspace limits, aim offset, sensitivity "
            "sweeps) and Figs. 5-6 into --out with report.md. Re-running with the same --out "
            "resumes campaign by campaign."
        ),
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="small version of every study (CI)")
    add_option(p, "--seed", default=0, help="seed shared by every campaign")
    add_option(
        p,
        "--perception",
        default="yolo",
        help="yolo (default: the shipped detector on rendered frames) or oracle",
    )
    add_option(p, "--workers", default=1, help="processes per campaign")
    add_option(
        p, "--throw-style", help=THROW_STYLE_HELP + "; every campaign of every study throws so"
    )
    _args.add_backend(p)
    p.add_argument(
        "--studies",
        default=",".join(ALL_STUDIES),
        help=f"comma-separated subset of: {', '.join(ALL_STUDIES)}",
    )
    add_option(
        p,
        "--methods",
        default=",".join(BUILTIN_METHODS),
        help="methods compared (built-ins or mypkg.module:MyMethod)",
    )
    add_option(p, "--throws", help="throws per method and campaign (overrides presets)")
    _args.add_force(p)
    p.add_argument("--no-paper-figures", action="store_true", help="skip Fig. 5 and Fig. 6")
    add_option(p, "--json", help="print the summaries as one JSON object")
    add_option(p, "--no-progress", help="no progress bars on stderr")
    p.set_defaults(func=handle)


def _check_out(out: str, force: bool) -> None:
    """--out: new, empty, an earlier reproduce run to resume, or anything with --force."""
    from quadcatch.fileio import check_output_dir

    def earlier(p: Path) -> bool:
        return (
            (p / "figures").is_dir()
            or (p / "report.md").is_file()
            or any((d / MANIFEST_NAME).is_file() for d in p.iterdir() if d.is_dir())
        )

    check_output_dir(out, option="--out", force=force, reusable=earlier)


def handle(args: argparse.Namespace) -> int:
    _check_out(args.out, args.force)
    cfg = ReproduceConfig(
        quick=args.quick,
        seed=args.seed,
        perception=args.perception,
        workers=args.workers,
        backend=args.backend,
        ray_address=args.ray_address,
        studies=_args.names(args.studies, "--studies", "table1,low"),
        methods=_args.names(args.methods, "--methods", "plane,gmm"),
        throws=args.throws,
        throw_style=args.throw_style,
        extra_figures=not args.no_paper_figures,
    )
    parts = [
        "quadcatch",
        "reproduce",
        "--out",
        args.out,
        "--perception",
        args.perception,
        "--seed",
        str(args.seed),
        "--workers",
        str(args.workers),
    ]
    if args.backend != "local":
        parts += ["--backend", args.backend]
    parts += ["--ray-address", args.ray_address] if args.ray_address else []
    parts += ["--quick"] if args.quick else []
    if cfg.studies != ALL_STUDIES:
        parts += ["--studies", ",".join(cfg.studies)]
    if cfg.methods != BUILTIN_METHODS:
        parts += ["--methods", ",".join(cfg.methods)]
    parts += ["--throws", str(args.throws)] if args.throws is not None else []
    parts += ["--throw-style", args.throw_style] if args.throw_style is not None else []
    parts += ["--no-paper-figures"] if args.no_paper_figures else []
    command = " ".join(shlex.quote(a) for a in parts)
    progress = not args.no_progress and show_progress()
    res = reproduce(args.out, cfg, progress=progress, command=command)
    if args.json:
        print_json(
            {
                "report": str(res.report_md),
                "wall_s": res.wall_s,
                "summaries": {
                    st: {c: s["methods"] for c, s in cs.items()} for st, cs in res.summaries.items()
                },
            }
        )
    else:
        print(res.report_md.read_text())
        log(f"reproduce: report in {res.report_md} ({res.wall_s:.0f} s)")
    return 0
