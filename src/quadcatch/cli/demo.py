"""``quadcatch demo`` — the main job: one full simulated episode (stand up, throw, catch with the
GMM method and the YOLO detector), its outcome printed, a video and a prediction plot written
(:mod:`quadcatch.experiments.demo`)."""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import Any

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import add_episode_options, add_option
from quadcatch.cli._viewer import add_viewer_option, open_viewer
from quadcatch.experiments.demo import DemoConfig, DemoResult, run_demo
from quadcatch.fileio import atomic_path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="one full episode: stand up, throw, catch (GMM + YOLO), video and plot",
        description=(
            "Stand up onto the rear legs, take a throw and catch it with the GMM method and "
            "the shipped YOLO detector, in simulation. Writes OUT/demo.mp4 (external view "
            "beside the onboard view with the detection box and the predicted trajectory), "
            "OUT/prediction.png, OUT/episode.jsonl and OUT/result.json. A missing part "
            "(stand-up artifact, GMM, detector) is an error naming how to make it."
        ),
    )
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    add_option(p, "--seed", default=0, help="the throw's seed (default 0)")
    add_episode_options(
        p, "--method", "--perception", "--object", "--aim", perception="yolo", object_name="D"
    )
    p.add_argument("--no-standup", action="store_true", help="start kneeling (skip the stand-up)")
    p.add_argument(
        "--view-size",
        type=_args.size_wh(max_px=1920, min_px=64),
        default=(640, 480),
        help="size of each view, WxH (default 640x480; 64 … 1920 px a side)",
    )
    _args.add_rerun(p)
    add_viewer_option(p)
    _args.add_force(p)
    add_option(p, "--json", help="print the outcome as one JSON object")
    p.set_defaults(func=handle)


#: what a demo writes into its folder: a folder holding only these is the demo's own to replace
DEMO_FILES = frozenset(
    {"demo.mp4", "prediction.png", "episode.jsonl", "result.json", "demo.rrd", ".lock"}
)


def _check_out(out: str, force: bool) -> None:
    """--out: new, empty, an earlier demo's folder (replaced), or anything with --force."""
    from quadcatch.fileio import check_output_dir

    def own(p: Path) -> bool:
        return all(f.name in DEMO_FILES or f.name.startswith(".") for f in p.iterdir())

    check_output_dir(out, option="--out", force=force, reusable=own)


def _own(args: argparse.Namespace) -> bool:
    """``--rerun OUT/demo.rrd``: the demo's own recording, replaced with its folder."""
    if args.rerun is None:
        return False
    p = Path(args.rerun)
    return p.name == "demo.rrd" and p.resolve().parent == Path(args.out).resolve()


def handle(args: argparse.Namespace) -> int:
    width, height = args.view_size
    _check_out(args.out, args.force)
    rrd = _args.rerun_file(argparse.Namespace(rerun=args.rerun, force=args.force or _own(args)))
    viewer = open_viewer(args)
    cfg = DemoConfig(
        seed=args.seed,
        method=args.method,
        perception=args.perception,
        object_name=args.object_name,
        aim=args.aim,
        standup=not args.no_standup,
        width=width,
        height=height,
    )
    from quadcatch.sim.episode_recording import group_observers

    with contextlib.ExitStack() as outputs:  # the recording appears once complete
        observers: list[Any] = []
        recording = None
        if rrd is not None:
            from quadcatch.sim.episode_recording import EpisodeRecording

            tmp = outputs.enter_context(atomic_path(rrd))
            recording = outputs.enter_context(
                contextlib.closing(EpisodeRecording(tmp, name="quadcatch demo"))
            )
            observers.append(recording)
        if viewer is not None:
            observers.append(outputs.enter_context(contextlib.closing(viewer)))
        res = run_demo(args.out, cfg, group_observers(observers))
        if recording is not None:
            recording.close(res.episode)
    ep = res.episode
    outcome = _outcome(res, rrd)
    if args.json:
        print_json(outcome)
        return 0
    _print_outcome(res, rrd)
    log(
        f"replay the catch: quadcatch catch --method {ep['method']} --aim {args.aim} --object "
        f"{ep['object_name']} --perception {ep['perception']} --seed {ep['seed']}"
        + ("" if args.no_standup else " --start standup")
    )
    return 0


def _outcome(res: DemoResult, rrd: Path | None) -> dict[str, Any]:
    """The demo's outcome as ``--json`` prints it."""
    ep = res.episode
    return {
        "success": ep["success"],
        "reason": ep["reason"],
        "method": ep["method"],
        "perception": ep["perception"],
        "object": ep["object_name"],
        "seed": ep["seed"],
        "standup_success": None if res.standup is None else res.standup["success"],
        "mean_power_w": ep["mean_power_w"],
        "mean_power_mech_w": ep["mean_power_mech_w"],
        "mean_power_elec_w": ep["mean_power_elec_w"],
        "target_err_at_close_m": ep["target_err_at_close_m"],
        "video": str(res.video),
        "plot": str(res.plot),
        "log": str(res.log),
        "video_frames": res.frames,
        "rerun": None if rrd is None else str(rrd),
    }


def _print_outcome(res: DemoResult, rrd: Path | None) -> None:
    """The demo's outcome in words: the stand-up, the catch, the files."""
    ep = res.episode
    if res.standup is not None:
        st = res.standup
        print(
            f"stand-up: {'ok' if st['success'] else 'FAILED'} ({st['reason']}), final pitch "
            f"{st['final_pitch_deg']:.1f}° (target {st['target_pitch_deg']:.1f}°), height "
            f"{st['final_height_m']:.3f} m"
        )
    verdict = "CAUGHT" if ep["success"] else f"missed ({ep['reason']})"
    power = (
        "–"
        if ep["mean_power_w"] is None
        else f"{ep['mean_power_w']:.1f} W mechanical (electrical estimate "
        f"{ep['mean_power_elec_w']:.0f} W, assumed motor constants)"
    )
    err = ep["target_err_at_close_m"]
    print(
        f"catch: {verdict} — object {ep['object_name']}, method {ep['method']}, perception "
        f"{ep['perception']}, seed {ep['seed']}; mean power {power}; target error at close "
        f"{'–' if err is None else f'{100 * err:.1f} cm'}"
    )
    print(f"video: {res.video} ({res.frames} frames); plot: {res.plot}; log: {res.log}"
          + ("" if rrd is None else f"; recording: {rrd}"))  # fmt: skip
