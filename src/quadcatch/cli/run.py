"""``quadcatch run`` — the catching pipeline on a chosen camera and robot, simulated or real.

``--camera sim --robot sim`` is one simulated episode, exactly ``quadcatch catch`` (same seed,
same result). ``--camera realsense --robot none`` runs perception and prediction on a desk and
prints a JSON line per processed frame (measurement, prediction, catch target).
``--camera realsense --robot go1`` drives the real Go1: it refuses to start without ``--dry-run``
or ``--i-understand-the-risks``, checks that the robot is kneeling before arming, passes every
command through the safety layer, and stops on Ctrl-C, SIGUSR1 or Enter (see docs/hardware.md).
``--camera sim --robot go1 --go1-ip 127.0.0.1`` is the same live path on loopback: the real SDK
binding, UDP and a simulated Go1 board that owns the episode's world
(:mod:`quadcatch.experiments.go1_loopback`); ``--camera realsense --robot go1 --go1-ip
127.0.0.1`` talks to a ``quadcatch sim board`` running beside it.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
from typing import Any

from quadcatch.cli import _args
from quadcatch.cli._common import dumps, log, print_json
from quadcatch.cli._options import (
    add_episode_options,
    add_option,
    episode_settings,
    flags_named,
)
from quadcatch.cli._streams import c_stdout_to_stderr
from quadcatch.errors import InputError

CAMERAS = ("sim", "realsense")
ROBOTS = ("sim", "go1", "none")
RISK_FLAG = "--i-understand-the-risks"


#: the shared episode options of ``quadcatch run`` (cli/_options.py); SIM_FLAGS only
#: matter with --camera sim
RUN_FLAGS = ("--method", "--predictor", "--controller", "--t-thresh", "--gmm", "--processing")
SIM_FLAGS = ("--aim", "--object", "--throw-style")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run",
        help="the pipeline on a simulated or real camera and robot",
        description="Runs the catching pipeline (the same object as in simulation) on the chosen "
        "camera and robot. On a real robot it refuses to start without --dry-run or "
        f"{RISK_FLAG}, and checks the robot is kneeling before arming.",
    )
    p.add_argument(
        "--camera",
        required=True,
        type=_camera,
        metavar="{sim,realsense,bag:FILE}",
        help="sim, realsense (a D455), or bag:FILE.bag / bag:FILE.db3 (a RealSense recording "
        "played in real time through the live pipeline)",
    )
    p.add_argument("--robot", required=True, choices=ROBOTS)
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="real robot: run the whole loop, log the commands it would send, send none",
    )
    p.add_argument(
        RISK_FLAG,
        dest="risks_accepted",
        action="store_true",
        help="real robot: you have gone through the safety checklist in docs/hardware.md",
    )
    add_episode_options(p, *RUN_FLAGS)
    add_option(
        p,
        "--perception",
        default=None,
        help="oracle (simulation only) or yolo; default: oracle in simulation, yolo live",
    )
    add_option(p, "--log", default=None, help="write the episode log (JSON lines)")
    _args.add_rerun(p)
    add_option(p, "--json", help="print one JSON object on stdout")
    sim = p.add_argument_group("simulation (--camera sim)")
    add_option(sim, "--seed", default=0, help="the throw's seed")
    add_episode_options(sim, *SIM_FLAGS)
    _add_hardware_options(p.add_argument_group("hardware"))
    _args.add_force(p)
    p.set_defaults(func=handle)


def _add_hardware_options(hw: argparse._ArgumentGroup) -> None:
    """The live robot's and camera's options (``--camera realsense|bag:FILE``, ``--robot go1``)."""
    hw.add_argument(
        "--calibration",
        type=_args.path,
        default=None,
        help="camera mount TOML: [mount] tilt_deg (or R_C_cam) and position_C_m",
    )
    hw.add_argument(
        "--width", type=_args.integer(320, 1280), default=848, help="RealSense colour width [px]"
    )
    hw.add_argument(
        "--height", type=_args.integer(180, 800), default=480, help="RealSense colour height [px]"
    )
    hw.add_argument("--serial", default=None, help="RealSense serial number")
    hw.add_argument(
        "--duration",
        type=_args.real(0.0, 3600.0, lo_open=True, unit="s"),
        default=10.0,
        help="how long to run [s] (10; at most 3600)",
    )
    _args.add_go1_link(
        hw,
        ip_help="the Go1's low-level address; 127.0.0.1: a simulated board (--camera sim starts "
        "one, or `quadcatch sim board`)",
    )
    hw.add_argument(
        "--torque-fraction",
        type=_args.real(0.0, 1.0, lo_open=True),
        default=0.5,
        help="fraction (0 … 1] of the Go1 torque limits the safety layer allows (live robot)",
    )
    hw.add_argument(
        "--delay-calibration",
        type=_args.path,
        default=None,
        metavar="FILE.toml",
        help="close earlier by the latency `quadcatch calibrate delay --robot go1 --out FILE` "
        "identified (its delay_compensation_s; live robot)",
    )
    hw.add_argument(
        "--command-log",
        type=_args.path,
        default=None,
        help="JSON lines of every command filtered by the safety layer",
    )


def _camera(text: str) -> str:
    from pathlib import Path

    if text in CAMERAS:
        return text
    if text.startswith("bag:"):  # a RealSense recording (librealsense reads these)
        from quadcatch.hardware.realsense_sources import RECORDING_SUFFIXES

        path = Path(text[4:])
        if path.suffix.lower() not in RECORDING_SUFFIXES:
            raise argparse.ArgumentTypeError(
                f"a RealSense recording is a .bag (ROS1) or .db3 (ROS2) file, got {str(path)!r}"
            )
        if not path.is_file():
            raise argparse.ArgumentTypeError(f"no recording at {str(path)!r}")
        return text
    raise argparse.ArgumentTypeError(
        f"must be sim, realsense or bag:FILE (a .bag or .db3 RealSense recording), got {text!r}"
    )


def _episode_config(args: argparse.Namespace) -> Any:
    from quadcatch.sim.episode import EpisodeConfig

    with flags_named():
        return EpisodeConfig(
            **episode_settings(args, *RUN_FLAGS, *SIM_FLAGS),
            perception=args.perception or ("oracle" if args.camera == "sim" else "yolo"),
        )


def _catch_settings(args: argparse.Namespace) -> Any:
    """The live run's :class:`~quadcatch.catching.settings.CatchSettings`: the shared options
    (the same table, the same defaults as in simulation: ``--controller`` and its own threshold
    unless ``--t-thresh`` is given) and ``--delay-calibration``'s compensation."""
    from quadcatch.catching.settings import CatchSettings

    fields = episode_settings(args, *RUN_FLAGS)
    comp = _delay_compensation_s(args)
    if comp:
        fields["controller_overrides"] = {"delay_compensation_s": comp}
    with flags_named():
        return CatchSettings(**fields)


def _live_session(args: argparse.Namespace) -> Any:
    """The :class:`~quadcatch.hardware.session.LiveSession` of the command line."""
    from quadcatch.hardware.calibration import CameraMount
    from quadcatch.hardware.session import LiveSession

    if args.calibration is None:
        raise InputError(
            "--camera realsense needs --calibration FILE with the camera's mount in C "
            "([mount] tilt_deg = θ, position_C_m = [x, y, z]); see docs/hardware.md"
        )
    return LiveSession(
        catch=_catch_settings(args),
        mount=CameraMount.from_toml(args.calibration),
        camera=args.camera,
        robot=args.robot,
        make_robot=None if args.robot == "none" else lambda clock: _raw_robot(args, clock),
        dry_run=args.dry_run,
        torque_fraction=args.torque_fraction,
        duration_s=args.duration,
        width_px=args.width,
        height_px=args.height,
        serial=args.serial,
        log_path=args.log,
        command_log=args.command_log,
        rerun_path=args.rerun,
    )


def _delay_compensation_s(args: argparse.Namespace) -> float:
    """``--delay-calibration``'s ``delay_compensation_s`` (0 without one)."""
    path = getattr(args, "delay_calibration", None)
    if path is None:
        return 0.0
    from quadcatch.config import load_toml

    src = _args.input_file(path, option="--delay-calibration", what="TOML")
    data = load_toml(src if src is not None else path)
    try:
        comp = float(data["episode"]["controller_overrides"]["delay_compensation_s"])
    except (KeyError, TypeError, ValueError):
        raise InputError(
            f"--delay-calibration {path}: no [episode.controller_overrides] "
            "delay_compensation_s = <seconds>; write the file with `quadcatch calibrate delay "
            "--robot go1 --out FILE.toml`"
        ) from None
    return comp  # its range is the controller config's to check (CatchControllerConfig)


def _loopback(args: argparse.Namespace) -> bool:
    """``--camera sim --robot go1``: the live path against a simulated board on loopback."""
    return bool(args.camera == "sim" and args.robot == "go1")


def _check_combination(args: argparse.Namespace) -> None:
    if getattr(args, "delay_calibration", None) is not None and args.camera == "sim":
        raise InputError(
            "--delay-calibration is for the live robot (--camera realsense|bag:FILE); in "
            "simulation give its [episode.controller_overrides] to `quadcatch campaign --config`"
        )
    import ipaddress

    if _loopback(args):
        if not ipaddress.IPv4Address(args.go1_ip).is_loopback:
            raise InputError(
                f"--camera sim --robot go1 drives a simulated board on loopback: add --go1-ip "
                f"127.0.0.1 (got --go1-ip {args.go1_ip}); the simulated camera sees only the "
                "simulated world, so a real Go1 needs --camera realsense"
            )
        if args.dry_run:
            raise InputError(
                "--dry-run sends nothing, so the simulated board's robot would never move and "
                "the throw never be caught; drop --dry-run (nothing physical moves on loopback)"
            )
        if args.rerun is not None or args.calibration is not None:
            raise InputError(
                "--rerun and --calibration do not apply to --camera sim --robot go1 (the "
                "simulated camera's mount is the robot model's)"
            )
        _args.output_file(args, "log", _args.LOG)
        _args.output_file(args, "command_log", _args.LOG)
        return
    if args.robot != "go1" and (args.dry_run or args.risks_accepted):
        raise InputError(
            f"--dry-run and {RISK_FLAG} are for the real robot (--robot go1); the simulator and "
            "--robot none send nothing to a robot"
        )
    if args.robot == "go1" and not (args.dry_run or args.risks_accepted):
        raise InputError(
            f"refusing to drive the real Go1 without --dry-run or {RISK_FLAG}. Go through the "
            "safety checklist in docs/hardware.md first, then try --dry-run"
        )
    if args.camera == "sim" and args.calibration is not None:
        raise InputError(
            f"--calibration {args.calibration} applies to --camera realsense; the simulated "
            "camera's mount is the robot model's"
        )
    if args.camera != "sim" and args.perception == "oracle":
        raise InputError(
            "--perception oracle needs the simulator's ground truth; with a RealSense or a "
            "recording use yolo"
        )
    _args.output_file(args, "log", _args.LOG)
    _args.output_file(args, "command_log", _args.LOG)
    _args.rerun_file(args)
    _args.input_file(args.calibration, option="--calibration", what="camera mount TOML")
    _args.input_file(args.gmm, option="--gmm", what="reach GMM JSON")


def handle(args: argparse.Namespace) -> int:
    _check_combination(args)
    if args.robot == "go1":  # the real Go1, or a simulated board on loopback
        with c_stdout_to_stderr():  # the SDK binding prints on fd 1: to stderr
            return _run_loopback(args) if _loopback(args) else _run_hardware(args)
    if args.camera == "sim":
        return _run_sim(args)
    return _run_hardware(args)


# ------------------------------------------------------------------------------------------
# --camera sim --robot go1 --go1-ip 127.0.0.1: the live path on loopback
# ------------------------------------------------------------------------------------------
def _run_loopback(args: argparse.Namespace) -> int:
    from quadcatch.experiments.go1_loopback import LoopbackConfig, run_loopback_episode
    from quadcatch.robot.safety import EmergencyStop, SafetyConfig

    cfg = _episode_config(args)
    estop = EmergencyStop()
    lcfg = LoopbackConfig(
        safety=SafetyConfig(torque_limit_fraction=args.torque_fraction, require_arming=True),
        power_protect_level=args.power_protect,
        go1_ip=args.go1_ip,
    )
    log(f"loopback: the real SDK over UDP to a simulated Go1 board on {args.go1_ip}")
    estop.install_signal_handlers((signal.SIGINT, signal.SIGUSR1))
    try:
        res = run_loopback_episode(
            cfg, args.seed, lcfg, estop=estop,
            log_path=None if args.log is None else str(args.log),
            command_log=args.command_log,
        )  # fmt: skip
    finally:
        estop.restore_signal_handlers()
    d = res.to_dict()
    d["camera"], d["robot"], d["go1_ip"] = args.camera, args.robot, args.go1_ip
    if args.log is not None:
        d["log"] = str(args.log)
    if args.json:
        print_json(d)
    else:
        r = res.result
        outcome = "caught" if r.success else f"missed ({r.reason})"
        what = f"{cfg.method} / {cfg.object_name} / aim {cfg.aim} / seed {args.seed}"
        t = d["loopback"]["timing"]
        print(
            f"sim/go1 over loopback: {what}: {outcome}; stop: {res.live.stop_reason}; "
            f"command→state {t['latency_median_ms']} ms median, {t['missed_cycles']} missed "
            f"of {t['ticks']} cycles"
        )
    return 0


# ------------------------------------------------------------------------------------------
# --camera sim: one simulated episode (exactly `quadcatch catch`), outcomes printed for --robot none
# ------------------------------------------------------------------------------------------
def _run_sim(args: argparse.Namespace) -> int:

    from quadcatch.fileio import atomic_path
    from quadcatch.hardware.live import outcome_record
    from quadcatch.sim.episode import TickObserver, run_episode
    from quadcatch.sim.episode_recording import group_observers

    cfg = _episode_config(args)
    observers: list[Any] = []
    if args.robot == "none":

        class Printer(TickObserver):
            n = 0

            def on_tick(self, world: Any, pipeline: Any) -> None:
                for out in pipeline.outcomes[self.n :]:
                    sys.stdout.write(dumps(outcome_record(out)) + "\n")
                self.n = len(pipeline.outcomes)
                if self.n and sys.stdout.isatty():
                    sys.stdout.flush()

        observers.append(Printer())
    with contextlib.ExitStack() as outputs:  # the recording appears once complete
        recording = None
        if args.rerun is not None:
            from quadcatch.sim.episode_recording import EpisodeRecording

            tmp = outputs.enter_context(atomic_path(args.rerun))
            recording = outputs.enter_context(contextlib.closing(EpisodeRecording(tmp)))
            observers.append(recording)
        r = run_episode(
            cfg,
            args.seed,
            log_path=None if args.log is None else str(args.log),
            observer=group_observers(observers),
        )
        if recording is not None:
            recording.close(r.to_dict())
    d = r.to_dict()
    d["camera"], d["robot"] = args.camera, args.robot
    if args.log is not None:
        d["log"] = str(args.log)
    if args.rerun is not None:
        d["rerun"] = str(args.rerun)
    if args.json or args.robot == "none":
        print_json({"type": "result", **d} if args.robot == "none" else d)
    else:
        outcome = "caught" if r.success else f"missed ({r.reason})"
        what = f"{cfg.method} / {cfg.object_name} / aim {cfg.aim} / seed {args.seed}"
        print(f"sim/{args.robot}: {what}: {outcome}")
    return 0


# ------------------------------------------------------------------------------------------
# --camera realsense: live (quadcatch.hardware.session)
# ------------------------------------------------------------------------------------------
def _run_hardware(args: argparse.Namespace) -> int:
    from quadcatch.hardware.session import run_session

    emit_lines = not args.json

    def emit(rec: dict[str, Any]) -> None:
        if emit_lines:
            sys.stdout.write(dumps(rec) + "\n")
            sys.stdout.flush()

    print_json(run_session(_live_session(args), emit=emit, log=log))
    return 0


def _raw_robot(args: argparse.Namespace, clock: Any) -> Any:
    """The robot behind the safety layer: the real Go1 over its SDK (sending nothing in a dry
    run), or the simulated one paced to the wall clock (``--robot sim``, the only place the
    live path touches the simulator)."""
    if args.robot == "go1":
        from quadcatch.hardware.go1_lowlevel import Go1LowLevelRobot

        return Go1LowLevelRobot(_args.go1_config(args), clock=clock, send_enabled=not args.dry_run)
    from quadcatch.hardware.live import PacedRobot
    from quadcatch.sim.world import World

    world = World()
    world.reset(0)
    return PacedRobot(world.robot, clock)
