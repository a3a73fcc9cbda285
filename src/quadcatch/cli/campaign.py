"""``quadcatch campaign`` — many throws per method on the same throws: the paper's Table I.

A thin shell over :func:`quadcatch.experiments.campaign.run_campaign`: options (or a TOML file)
→ :class:`~quadcatch.experiments.campaign.CampaignConfig` → results in ``--out``. Without
``--json`` a progress bar runs on stderr and the Table I-like summary is printed as markdown; with
``--json`` stdout carries JSON lines: one ``{"type": "throw", …}`` per throw as soon as it ends,
then one ``{"type": "summary", …}``.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadcatch.catching.settings import parse_t_thresh
from quadcatch.cli import _args
from quadcatch.cli._common import dumps, log, show_progress
from quadcatch.cli._options import THROW_STYLE_HELP, add_option
from quadcatch.config import load_toml
from quadcatch.errors import ConfigError
from quadcatch.experiments.campaign import (
    BUILTIN_METHODS,
    DEFAULT_EPISODE_FN,
    MAX_THROWS,
    CampaignConfig,
    run_campaign,
    summary_markdown,
)

_CLI_KEYS = {
    "methods": "methods",
    "aim": "aim",
    "throws": "throws",
    "seed": "seed",
    "object": "object_name",
    "perception": "perception",
    "predictor": "predictor",
    "episode_fn": "episode_fn",
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign",
        help="run many throws per catch method (Table I), resumable and parallel",
        description=(
            "Run every method on the same seeded throws and summarise success (Wilson 95 %% "
            "interval) and mean power like the paper's Table I. Re-running with the same --out "
            "resumes; a different configuration there is refused."
        ),
    )
    add_campaign_arguments(p)
    add_option(p, "--workers", default=1, help="parallel processes (default 1)")
    _args.add_backend(p)
    p.add_argument("--out", required=True, help="output folder (manifest, results.jsonl, summary)")
    _args.add_force(p)
    add_option(p, "--json", help="JSON lines on stdout: one per throw, then a summary")
    add_option(p, "--no-progress", help="no progress bar on stderr")
    p.set_defaults(func=handle)


def add_campaign_arguments(p: argparse.ArgumentParser) -> None:
    """The options that make a :class:`CampaignConfig` (shared with other commands)."""
    add_option(
        p,
        "--methods",
        help=f"comma-separated: {', '.join(BUILTIN_METHODS)} or user classes by import path "
        "mypkg.module:MyMethod (default: all three)",
    )
    add_option(
        p,
        "--aim",
        default=None,
        help="center (default), low, left, right, up, or x,y,z in the catch frame [m]",
    )
    add_option(p, "--throws", help=f"throws per method (default 50; at most {MAX_THROWS})")
    add_option(
        p, "--seed", default=None, help="campaign seed S; throw i uses SeedSequence(S) child i"
    )
    # the episode's options (the one table), "not given" here: the TOML's or the campaign's own
    add_option(
        p,
        "--object",
        default=None,
        dest="object",
        help="thrown object A–D (default D, the test object)",
    )
    add_option(p, "--perception", default=None, help="yolo (default) or oracle (no rendering)")
    add_option(
        p, "--predictor", default=None, help="trajectory predictor name or mypkg.module:MyPredictor"
    )
    add_option(
        p,
        "--controller",
        default=None,
        help="catching controller preset (the episode's default when not given; `paper` "
        "runs the seed paper's law); sets [episode] controller",
    )
    add_option(
        p, "--throw-style", default=None, help=THROW_STYLE_HELP + "; sets [episode] throw_style"
    )
    add_option(
        p,
        "--t-thresh",
        default=None,
        help="closing threshold [s], published or tuned (default: the controller's own); "
        "sets [episode] t_thresh_s",
    )
    p.add_argument(
        "--config",
        metavar="FILE.toml",
        help="TOML with a [campaign] table (these options) and an [episode] table (episode "
        "settings: latency, noise, delays…); command-line options win",
    )
    p.add_argument(
        "--episode-fn",
        help=f"advanced: your own episode function (config, seed) -> dict by import path "
        f"(default {DEFAULT_EPISODE_FN})",
    )


def config_from_args(args: argparse.Namespace) -> CampaignConfig:
    """Merge the TOML file (if any) and the explicit options into a :class:`CampaignConfig`."""
    data: dict[str, Any] = {}
    if args.config:
        _args.input_file(args.config, option="--config", what="TOML")
        doc = load_toml(args.config)
        unknown = sorted(set(doc) - {"campaign", "episode"})
        if unknown:
            raise ConfigError(
                f"{args.config}: unknown table(s) {', '.join(unknown)}; valid: campaign, episode"
            )
        camp = doc.get("campaign", {})
        if not isinstance(camp, Mapping):
            raise ConfigError(f"{args.config}: [campaign] must be a table")
        data.update(camp)
        if "object" in data:
            data["object_name"] = data.pop("object")
        if "episode" in doc:
            data["episode"] = doc["episode"]
    for opt, key in _CLI_KEYS.items():
        value = getattr(args, opt, None)
        if value is not None:
            data[key] = value
    for opt, key in (("controller", "controller"), ("throw_style", "throw_style"),
                     ("t_thresh", "t_thresh_s")):  # fmt: skip
        value = getattr(args, opt, None)
        if value is not None and opt == "t_thresh":
            value = parse_t_thresh(value)  # seconds in the campaign's id, "published" or typed
        if value is not None:
            data["episode"] = {**dict(data.get("episode") or {}), key: value}
    return CampaignConfig.from_dict(data)


def check_campaign_out(out: str | Path, force: bool) -> Path:
    """A campaign's ``--out``: new, empty, a campaign folder to resume (its manifest decides;
    results without one are named as such), or any folder with ``--force``."""
    from quadcatch.experiments.campaign.manifest import check_campaign_folder
    from quadcatch.fileio import check_output_dir

    return check_output_dir(out, option="--out", force=force, reusable=check_campaign_folder)


def handle(args: argparse.Namespace) -> int:
    backend = _args.backend(args)
    check_campaign_out(args.out, args.force)
    cfg = config_from_args(args)

    def on_record(rec: dict[str, Any]) -> None:
        if args.json:
            print(dumps({"type": "throw", **rec}), flush=True)

    res = run_campaign(
        cfg,
        args.out,
        workers=args.workers,
        backend=backend,
        on_record=on_record,
        progress=not args.no_progress and show_progress(),
    )
    if res.resumed:
        log(f"campaign: resumed {res.resumed} throws already in {args.out}")
    if args.json:
        print(dumps({"type": "summary", "out": str(res.out), **res.summary}), flush=True)
    else:
        print(summary_markdown(res.summary))
        log(f"campaign: results in {res.out}/results.jsonl, summary in {res.out}/summary.md")
    return 0
