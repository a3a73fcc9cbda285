"""``quadcatch standup`` — the Go1 stands up onto its rear feet and knees in simulation.

A thin shell over :mod:`quadcatch.standup`: load the shipped trajectory (or solve a new one with
``--optimize``, printing IPOPT's report), track it at 1 kHz with joint PD + feed-forward, hold
the kneeling pose, and print the outcome (``--json``: one object with ``success``,
``final_pitch_deg``, ``final_height_m``, ``held_s``, ``max_torque_ratio`` and more).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if "mujoco" not in sys.modules and not (
    os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
):
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering unless the user chose

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import add_option
from quadcatch.cli._viewer import add_viewer_option, each_tick, open_viewer
from quadcatch.errors import InputError
from quadcatch.fileio import atomic_path

if TYPE_CHECKING:
    from quadcatch.sim.standup_run import StandupRunConfig
    from quadcatch.sim.video import VideoRecorder
    from quadcatch.sim.world import World
    from quadcatch.standup.optimize import PlanarTrajectory


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "standup",
        help="stand up onto the rear legs in simulation (optimised trajectory + 1 kHz tracking)",
        description=(
            "Track the shipped stand-up trajectory (or, with --optimize, solve a new one with "
            "IPOPT first) in the simulated Go1, hold the kneeling pose, and print the outcome."
        ),
    )
    p.add_argument("--optimize", action="store_true", help="solve the trajectory first (IPOPT)")
    p.add_argument("--save", metavar="PATH", help="with --optimize: write the artifact here")
    p.add_argument("--artifact", metavar="PATH", help="track this artifact (.npz) instead")
    p.add_argument(
        "--mu",
        type=_args.real(0.05, 2.0),
        default=None,
        help="with --optimize: friction-cone μ (0.05 … 2)",
    )
    p.add_argument("--pd-only", action="store_true", help="track without feed-forward torques")
    p.add_argument(
        "--hold-s",
        type=_args.real(0.0, 600.0, unit="s"),
        default=10.0,
        help="how long to hold [s] (10; at most 600)",
    )
    add_option(p, "--seed", default=0, help="world seed (0)")
    add_option(p, "--video", help="write an external-view MP4 (headless)")
    add_option(p, "--plot", help="plot the planned trajectory (PNG/PDF/SVG)")
    add_viewer_option(p)
    add_option(p, "--json", help="print one JSON object on stdout")
    _args.add_force(p)
    p.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:
    from quadcatch.sim.standup_run import StandupRunConfig, run_standup
    from quadcatch.standup.artifact import interpolate
    from quadcatch.standup.tracking import TrackingConfig

    if args.save and not args.optimize:
        raise InputError("--save needs --optimize (it writes the newly solved trajectory)")
    if args.optimize and args.artifact:
        raise InputError("choose one of --optimize and --artifact")
    video = _args.output_file(args, "video", _args.VIDEO)
    _args.output_file(args, "plot", _args.PLOT)
    _args.output_file(args, "save", _args.NPZ)
    _args.input_file(args.artifact, option="--artifact", what="stand-up artifact (.npz)")
    if args.artifact is not None and Path(args.artifact).suffix.lower() != ".npz":
        raise InputError(f"--artifact {args.artifact}: a stand-up artifact is an .npz file")
    viewer = open_viewer(args)
    traj, out = _plan(args)
    if args.plot:
        from quadcatch.standup.plot import plot_plan

        log(f"plot written: {plot_plan(traj, args.plot)}")
    run_cfg = StandupRunConfig(
        hold_s=float(args.hold_s), tracking=TrackingConfig(feedforward=not args.pd_only)
    )
    outputs = contextlib.ExitStack()  # the video appears under its name once complete
    world, recorder = _video(outputs, video, run_cfg)
    if viewer is not None:
        outputs.enter_context(contextlib.closing(viewer))
    on_tick = each_tick(recorder, viewer)
    with outputs:
        res = run_standup(run_cfg, interpolate(traj), seed=args.seed, world=world, on_tick=on_tick)
    if recorder is not None:
        log(f"video written: {args.video}")
        out["video"] = args.video
    result = {**res.to_dict(), **out}
    if args.json:
        print_json(result)
    else:
        status = "success" if res.success else f"failed ({res.reason})"
        print(
            f"stand-up {status}: pitch {res.final_pitch_deg:.1f}° (keyframe "
            f"{res.target_pitch_deg:.1f}°), height {res.final_height_m:.3f} m (keyframe "
            f"{res.target_height_m:.3f} m), held {res.held_s:.1f} s, max |τ|/limit "
            f"{res.max_torque_ratio:.2f}"
        )
    return 0


def _plan(args: argparse.Namespace) -> tuple[PlanarTrajectory, dict[str, object]]:
    """The trajectory to track — solved now (``--optimize``, saved with ``--save``) or the
    ``--artifact``'s — and what the result records about it."""
    from quadcatch.sim.standup_run import solve_standup_measured
    from quadcatch.standup.artifact import load_artifact, save_artifact
    from quadcatch.standup.optimize import StandupOptConfig

    out: dict[str, object] = {}
    if not args.optimize:
        art = load_artifact(args.artifact)
        out["artifact"] = str(art.path)
        out["solver"] = art.trajectory.report.to_dict()
        return art.trajectory, out
    cfg = StandupOptConfig()
    if args.mu is not None:
        cfg = dataclasses.replace(cfg, friction_mu=args.mu)
    log("solving the stand-up trajectory with IPOPT …")
    traj = solve_standup_measured(cfg)
    rep = traj.report
    log(
        f"IPOPT: {rep.status}, {rep.iterations} iterations, {rep.solve_time_s:.1f} s, "
        f"max constraint violation {rep.max_constraint_violation:.2e}"
    )
    out["solver"] = rep.to_dict()
    if not rep.success:
        log("the solver did not converge; tracking its last iterate anyway")
    if args.save:
        path = save_artifact(traj, args.save)
        log(f"artifact written: {path} (+ {Path(path).with_suffix('.json').name})")
        out["artifact"] = str(path)
    return traj, out


def _video(
    outputs: contextlib.ExitStack, video: Path | None, run_cfg: StandupRunConfig
) -> tuple[World | None, VideoRecorder | None]:
    """The world and the recorder of ``--video`` (entered into ``outputs``: the file appears
    under its name once complete), or (None, None)."""
    if video is None:
        return None, None
    from quadcatch.sim.video import ExternalViewConfig, VideoRecorder
    from quadcatch.sim.world import World

    world = World(run_cfg.world)
    view = ExternalViewConfig(
        lookat_world_m=(-0.15, 0.0, 0.25), distance_m=1.6, azimuth_deg=100.0, elevation_deg=-10.0
    )
    tmp = outputs.enter_context(atomic_path(video))
    recorder = outputs.enter_context(contextlib.closing(VideoRecorder(world.model, str(tmp), view)))
    return world, recorder
