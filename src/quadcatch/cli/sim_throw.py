"""``quadcatch sim throw`` — one throw at the kneeling robot (nobody catches it).

A thin shell over :func:`quadcatch.sim.throw_run.run_throw`: the robot holds the kneeling pose
while the thrower's hand carries the object along its arc and releases it towards the aim;
``--csv`` writes the object's true track in C at the onboard camera's frame times (hand phase
included; readable by ``quadcatch predict``), ``--video`` an external view, ``--onboard-video``
what the onboard camera sees (RGB beside colourised depth), ``--json`` one JSON object with at
least ``release_t``, ``flight_time_s``, ``arrival_point`` and ``trunk_pitch_drift_deg``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

if "mujoco" not in sys.modules and not (
    os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
):
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering unless the user chose

import contextlib

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import THROW_STYLE_HELP, add_option
from quadcatch.cli._viewer import add_viewer_option, open_viewer
from quadcatch.conventions import (
    AIM_PRESETS,
    DEFAULT_THROW_STYLE,
    FLIGHT_TIME_RANGE_S,
    OBJECTS,
    THROW_STYLES,
)
from quadcatch.errors import InputError
from quadcatch.fileio import atomic_path
from quadcatch.robot.aim import check_aim


def add_parser(simsub: argparse._SubParsersAction) -> None:
    p = simsub.add_parser(
        "throw",
        help="throw an object at the kneeling robot; track CSV, videos, arrival point",
        description=(
            "The simulated Go1 kneels and holds still while a thrower releases an object 2 m in "
            "front of it towards an aim point (presets from the robot's workspace, or x,y,z in "
            "the catch frame C). Same seed, same throw, bit for bit."
        ),
    )
    add_option(
        p,
        "--aim",
        default="center",
        help=f"aim preset ({', '.join(AIM_PRESETS)}) or 'x,y,z' in C [m] (default center)",
    )
    add_option(p, "--seed", default=0, help="seed of the throw and the sensor noise (0)")
    add_option(
        p,
        "--object",
        default="B",
        help=f"object {', '.join(sorted(OBJECTS))} (default B)",
        dest="object",
    )
    p.add_argument("--no-drag", action="store_true", help="switch air drag off")
    p.add_argument("--exact", action="store_true", help="no scatter, jitter or spin (on the aim)")
    add_option(p, "--throw-style", default=DEFAULT_THROW_STYLE, help=THROW_STYLE_HELP)
    p.add_argument(
        "--flight-time",
        type=_args.real(*FLIGHT_TIME_RANGE_S, unit="s"),
        default=None,
        help="mean flight time [s] (0.45; {:g} … {:g})".format(*FLIGHT_TIME_RANGE_S),
    )
    add_option(p, "--video", help="external-view MP4")
    p.add_argument("--onboard-video", metavar="FILE", help="onboard RGB | depth MP4")
    p.add_argument(
        "--resolution",
        type=_args.size_wh(max_px=1280),
        default=(640, 480),
        help="onboard camera WxH (640x480; at most 1280 px a side)",
    )
    p.add_argument(
        "--shadows", action="store_true", help="render cast shadows (nicer videos, ≈ 4× slower)"
    )
    p.add_argument(
        "--tilt",
        type=_args.real(-45.0, 60.0, unit="°"),
        default=None,
        help="camera tilt θ below horizontal [deg] (10; −45 … 60)",
    )
    p.add_argument("--csv", metavar="FILE", help="write the true track t,x,y,z in C")
    p.add_argument(
        "--after",
        type=_args.real(0.0, 10.0, unit="s"),
        default=0.5,
        help="simulate this long after arrival [s] (0.5; at most 10)",
    )
    add_viewer_option(p)
    _args.add_force(p)
    add_option(p, "--json", help="print one JSON object on stdout")
    p.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:
    from quadcatch.sim.render import CameraConfig
    from quadcatch.sim.scene import SceneConfig
    from quadcatch.sim.throw_run import ThrowRunConfig, run_throw, write_track_csv
    from quadcatch.sim.thrower import ThrowConfig

    if args.object not in OBJECTS:
        raise InputError(
            f"unknown object {args.object!r}; choose one of {', '.join(sorted(OBJECTS))}"
        )
    check_aim(args.aim)  # before a video's folder is made
    tc = ThrowConfig(
        object=args.object, drag=not args.no_drag, style=THROW_STYLES[args.throw_style]
    )
    if args.flight_time is not None:
        half = min(tc.flight_time_half_width_s, 0.5 * args.flight_time)
        tc = dataclasses.replace(tc, flight_time_s=args.flight_time, flight_time_half_width_s=half)
    if args.exact:
        tc = tc.exact()
    csv = _args.output_file(args, "csv", _args.CSV)
    _args.output_file(args, "video", _args.VIDEO)
    _args.output_file(args, "onboard_video", _args.VIDEO)
    w, h = args.resolution
    tilt = {} if args.tilt is None else {"tilt_deg": args.tilt}
    viewer = open_viewer(args)
    with contextlib.ExitStack() as stack:
        if viewer is not None:
            stack.enter_context(contextlib.closing(viewer))
        video, onboard = (
            None if v is None else str(stack.enter_context(atomic_path(v)))
            for v in (args.video, args.onboard_video)
        )
        cfg = ThrowRunConfig(
            throw=tc,
            aim=args.aim,
            seed=args.seed,
            camera=CameraConfig(width=w, height=h, **tilt),
            after_arrival_s=args.after,
            scene=SceneConfig(shadows=args.shadows),
            external_video=video,
            onboard_video=onboard,
        )
        result = run_throw(cfg, on_tick=viewer)
        if csv is not None:
            with atomic_path(csv) as tmp:
                write_track_csv(tmp, result.track)
    out = result.to_dict()
    out["seed"] = args.seed
    out["csv"] = args.csv
    if args.json:
        print_json(out)
    else:
        a = result.arrival_point
        where = (
            "did not reach the catch plane"
            if a is None
            else (
                f"crossed x = {a[0]:.2f} m at y = {a[1]:+.3f}, z = {a[2]:+.3f} m (t = "
                f"{result.arrival_t_s:.3f} s)"
            )
        )
        print(
            f"object {out['object']} aimed {out['aim']} {[round(v, 3) for v in out['aim_C']]}: "
            f"released at t = {out['release_t']:.3f} s, flight {out['flight_time_s']:.3f} s, "
            f"{where}; trunk pitch drift {result.trunk_pitch_drift_deg:.3f}°; "
            f"{result.frames} frames, {result.sim_s:.2f} s simulated in {result.wall_s:.2f} s"
        )
        for what, path in (
            ("track", args.csv),
            ("video", args.video),
            ("onboard video", args.onboard_video),
        ):
            if path:
                log(f"wrote {what} {path}")
    return 0
