"""``quadcatch sim hold`` — the simulated Go1 holds the kneeling pose; prints the hold figures.

A thin shell over :func:`quadcatch.sim.kneel.run_kneel_hold`: pitch drift, largest slip of a
ground contact, largest torque / limit ratio; optionally an external-view MP4 (headless,
``MUJOCO_GL=egl``) or MuJoCo's interactive viewer where a display exists.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time

if "mujoco" not in sys.modules and not (
    os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
):
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering unless the user chose

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import add_option
from quadcatch.cli._viewer import add_viewer_option, each_tick, open_viewer
from quadcatch.fileio import atomic_path


def add_parser(simsub: argparse._SubParsersAction) -> None:
    p = simsub.add_parser(
        "hold",
        help="hold the kneeling pose and report pitch drift, slip and torque ratio",
        description=(
            "Reset the simulated Go1 to the kneeling keyframe and hold it with joint PD + "
            "feed-forward at 1 kHz. Prints trunk_pitch_drift_deg, max_slip_m, max_torque_ratio."
        ),
    )
    p.add_argument(
        "--seconds",
        type=_args.real(0.0, 600.0, lo_open=True, unit="s"),
        default=10.0,
        help="simulated duration [s] (10; at most 600)",
    )
    add_option(p, "--video", help="write an external-view MP4 (headless)")
    add_viewer_option(p)
    add_option(p, "--seed", default=0, help="reset seed (0)")
    _args.add_actuator(p)
    _args.add_force(p)
    add_option(p, "--json", help="print one JSON object on stdout")
    p.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:

    from quadcatch.sim.kneel import run_kneel_hold
    from quadcatch.sim.world import World, WorldConfig

    video = _args.output_file(args, "video", _args.VIDEO)
    viewer = open_viewer(args)
    act = _args.actuator_config(args)
    cfg = WorldConfig(actuator=act, seed=args.seed)
    world = World(cfg)
    recorder = None
    outputs = contextlib.ExitStack()  # the video appears under its name once complete
    if video is not None:
        from quadcatch.sim.video import VideoRecorder

        tmp_video = outputs.enter_context(atomic_path(video))
        recorder = outputs.enter_context(
            contextlib.closing(VideoRecorder(world.model, str(tmp_video)))
        )
    if viewer is not None:
        outputs.enter_context(contextlib.closing(viewer))
    t0 = time.perf_counter()
    with outputs:
        report = run_kneel_hold(world, args.seconds, on_tick=each_tick(recorder, viewer))
    wall = time.perf_counter() - t0
    out = report.to_dict()
    out.update(
        {
            "wall_s": wall,
            "actuator_delay_s": act.delay_s,
            "actuator_lag_tau_s": act.lag_tau_s,
            "hold_kp_nm_rad": cfg.hold_kp_nm_rad,
            "hold_kd_nms_rad": cfg.hold_kd_nms_rad,
            "video": args.video,
            "video_frames": recorder.writer.frames_written if recorder is not None else 0,
        }
    )
    if args.json:
        print_json(out)
    else:
        if args.video:
            log(f"wrote {args.video} ({out['video_frames']} frames)")
        print(
            f"held {report.seconds:.1f} s at pitch {report.trunk_pitch_deg:.2f}°: "
            f"pitch drift {report.trunk_pitch_drift_deg:.3f}° (final "
            f"{report.final_pitch_drift_deg:+.3f}°), max slip {report.max_slip_m * 1000:.2f} mm, "
            f"max torque/limit {report.max_torque_ratio:.3f}, "
            f"{'FELL' if report.fell else 'stable'}; wall {wall:.2f} s"
        )
    return 0
