"""``quadcatch catch`` — one simulated throw and catch (seed paper Sec. III-D, Sec. IV)."""

from __future__ import annotations

import argparse
import contextlib
from typing import Any

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import (
    add_episode_options,
    add_option,
    episode_settings,
    flags_named,
)
from quadcatch.cli._viewer import add_viewer_option, open_viewer

#: the shared episode options of ``quadcatch catch`` (cli/_options.py), in help order
EPISODE_FLAGS = (
    "--method", "--predictor", "--aim", "--object", "--perception", "--controller", "--t-thresh",
    "--gmm", "--latency", "--processing", "--contact", "--start", "--throw-style",
)  # fmt: skip


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "catch",
        help="one simulated throw and catch; prints the outcome",
        description="Throws one object at the kneeling robot and runs the catching pipeline "
        "(perception → prediction → catch point → Cartesian PD, closing at t_thresh). A missed "
        "catch is a result (exit 0), with its reason.",
    )
    add_episode_options(p, *EPISODE_FLAGS[:3])
    add_option(p, "--seed", default=0, help="the throw's seed")
    add_episode_options(p, *EPISODE_FLAGS[3:])
    add_option(p, "--log", default=None, help="write the episode log (JSON lines)")
    add_option(p, "--video", default=None, help="MP4: external + onboard view, prediction drawn")
    _args.add_rerun(p)
    add_viewer_option(p)
    add_option(p, "--json", help="print one JSON object on stdout")
    _args.add_force(p)
    p.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:
    from quadcatch.experiments.campaign.episode_fn import validate_sim_config
    from quadcatch.fileio import atomic_path
    from quadcatch.sim.episode import EpisodeConfig, run_episode
    from quadcatch.sim.episode_recording import group_observers

    log_path = _args.output_file(args, "log", _args.LOG)
    video = _args.output_file(args, "video", _args.VIDEO)
    rrd = _args.rerun_file(args)
    _args.input_file(args.gmm, option="--gmm", what="reach GMM JSON")
    settings = episode_settings(args, *EPISODE_FLAGS)
    with flags_named():
        cfg = EpisodeConfig(**settings)
    validate_sim_config(cfg)  # the GMM and the detector there before any file is begun
    viewer = open_viewer(args)
    with contextlib.ExitStack() as outputs:  # each file appears under its name once complete
        tmp_log, tmp_video, tmp_rrd = (
            None if f is None else outputs.enter_context(atomic_path(f))
            for f in (log_path, video, rrd)
        )
        observers: list[Any] = []
        if tmp_video is not None:
            from quadcatch.sim.episode_video import EpisodeVideo

            observers.append(outputs.enter_context(contextlib.closing(EpisodeVideo(tmp_video))))
        recording = None
        if tmp_rrd is not None:
            from quadcatch.sim.episode_recording import EpisodeRecording

            recording = outputs.enter_context(contextlib.closing(EpisodeRecording(tmp_rrd)))
            observers.append(recording)
        if viewer is not None:
            observers.append(outputs.enter_context(contextlib.closing(viewer)))
        r = run_episode(
            cfg,
            args.seed,
            log_path=None if tmp_log is None else str(tmp_log),
            observer=group_observers(observers),
            render_scene=video is not None,
        )
        if recording is not None:
            recording.close(r.to_dict())
    d = r.to_dict()
    if args.video is not None:
        d["video"] = str(args.video)
    if args.log is not None:
        d["log"] = str(args.log)
    if args.rerun is not None:
        d["rerun"] = str(args.rerun)
    if args.json:
        print_json(d)
    else:
        outcome = "caught" if r.success else f"missed ({r.reason})"
        print(f"{cfg.method} / {cfg.object_name} / aim {cfg.aim} / seed {args.seed}: {outcome}")
        if r.t_close_s is not None:
            print(f"  closed at {r.t_close_s:.3f} s, target error at close "
                  f"{(r.target_err_at_close_m or 0) * 100:.1f} cm")  # fmt: skip
        mats = r.extra.get("contact", {}).get("materials")
        if mats:
            f = mats["foot"]
            print(f"  contact ({r.extra['contact']['model']}): K {f['stiffness_n_m']:.0f} N/m, "
                  f"e {f['restitution']:.2f}, foot μ {f['friction']:.2f}, "
                  f"patch {f['patch_radius_m'] * 1e3:.1f} mm")  # fmt: skip
        if r.mean_power_w is not None:
            print(f"  mean power {r.mean_power_w:.1f} W mechanical (electrical estimate "
                  f"{r.mean_power_elec_w:.1f} W with assumed motor constants)")  # fmt: skip
        log(f"  {r.timings['ticks']:.0f} ticks in {r.timings['wall_s']:.2f} s wall")
    return 0
