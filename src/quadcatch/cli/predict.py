"""``quadcatch predict`` — replay a track of observed positions through the throw-start trigger,
a trajectory predictor and a catch-point method, row by row (the seed paper's Fig. 5).

::

    quadcatch predict TRACK.csv [--method plane|min-distance|gmm|pkg.module:Class] [--gmm FILE]
        [--x-offset M] [--center X,Y,Z] [--predictor paper|ols|known-g|weighted|pkg.module:Class]
        [--start-speed M_S] [--json] [--plot FILE]

The rows go through the pipeline's own estimator (:func:`quadcatch.catching.estimator.
build_estimator`): the same release trigger — three fast row pairs in a row, the confirming rows
fed to the fit — and the same catch-point method and predictor as a simulated or live episode.
"""

from __future__ import annotations

import argparse
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.catching.estimator import CatchEstimator, build_estimator
from quadcatch.catching.pipeline import PipelineConfig
from quadcatch.catching.selection import CatchTarget
from quadcatch.catching.track import TrackReplay, read_track, replay_track
from quadcatch.cli import _args
from quadcatch.cli._common import log, parse_vector, print_json
from quadcatch.cli._options import add_episode_options, add_option
from quadcatch.conventions import THROW_START_SPEED_M_S, X_OFFSET_M


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "predict",
        help="predict a thrown object's trajectory and catch point from a t,x,y,z track",
        description=(
            "Reads rows t,x,y,z (absolute seconds, metres in the catch frame C), waits for the "
            "throw start (speed between rows above --start-speed), refines the ballistic fit row "
            "by row and prints how the prediction and the catch target evolve; 'now' is the last "
            "row's time. Exit 2 on a malformed row (with its row number)."
        ),
    )
    p.add_argument("track", metavar="TRACK.csv", help="rows t,x,y,z; '#' comments, optional header")
    add_episode_options(p, "--method", "--predictor", "--gmm")
    p.add_argument(
        "--x-offset",
        type=_args.real(-1.0, 1.0, unit="m"),
        default=X_OFFSET_M,
        metavar="M",
        help=f"catch plane x for --method plane [m] (default {X_OFFSET_M}; −1 … 1)",
    )
    p.add_argument(
        "--center",
        metavar="X,Y,Z",
        help="centre for --method min-distance [m, C] (default: the Go1's nominal centre between "
        "the front feet in the kneeling pose)",
    )
    p.add_argument(
        "--start-speed",
        type=_args.real(0.0, 30.0, lo_open=True, unit="m/s"),
        default=THROW_START_SPEED_M_S,
        metavar="M_S",
        help=f"throw-start speed threshold [m/s] (default {THROW_START_SPEED_M_S})",
    )
    add_option(p, "--json", help="print one JSON object on stdout")
    add_option(p, "--plot", help="write a Fig. 5-style plot (PNG/PDF/SVG)")
    _args.add_force(p)
    p.set_defaults(func=handle)


@lru_cache(maxsize=1)
def nominal_center_C() -> tuple[float, float, float]:
    """The nominal centre between the front feet (kneeling keyframe), from the robot model."""
    from quadcatch.robot.workspace import CatchFrame, Workspace

    c = Workspace(CatchFrame.from_kneel_keyframe()).nominal_center_C
    return (float(c[0]), float(c[1]), float(c[2]))


def _center(text: str) -> tuple[float, float, float]:
    """``--center X,Y,Z``: three finite numbers in C [m] near the robot (mm typed for m named)."""
    from quadcatch.config import require_point_near
    from quadcatch.conventions import AIM_DISTANCE_MAX_M

    c = parse_vector(text, what="--center")
    require_point_near("--center", c, AIM_DISTANCE_MAX_M, "the front feet reach ≈ 0.2 m")
    return (float(c[0]), float(c[1]), float(c[2]))


def _build_estimator(args: argparse.Namespace, n_rows: int) -> CatchEstimator:
    """The pipeline's estimator with the command's method, predictor, GMM, catch plane and
    release speed, on the nominal centre (or ``--center``); no floor."""
    pcfg = PipelineConfig(
        method=args.method,
        predictor=args.predictor,
        gmm_path=args.gmm,
        x_offset_m=args.x_offset,
        throw_start_speed_m_s=args.start_speed,
    )
    center = _center(args.center) if args.center else nominal_center_C()
    return build_estimator(pcfg, center, None, max_stored_points=max(256, n_rows))


def _target_dict(t: CatchTarget) -> dict[str, Any] | None:
    if not t:
        return None
    assert t.position_m is not None
    return {"t": float(t.t_s or 0.0), "position": [float(v) for v in t.position_m]}


def result_dict(rep: TrackReplay, args: argparse.Namespace) -> dict[str, Any]:
    pred = rep.predictor
    ready = pred.ready
    return {
        "track": str(args.track),
        "method": args.method,
        "predictor": args.predictor,
        "now": rep.t_now_s,
        "throw_start_t": rep.throw_start_t_s,
        "t0": float(pred.t0) if ready else None,
        "coefficients": pred.coefficients() if ready else None,
        "n_used": pred.n_used,
        "used": rep.used,
        "catch": _target_dict(rep.target),
        "catch_reason": rep.target.reason,
        "rows": [
            {
                "t": r.t_s,
                "started": r.started,
                "n_used": r.n_used,
                "catch": _target_dict(r.target),
                "reason": r.target.reason,
            }
            for r in rep.rows
        ],
        "rejections": [
            {"t": r.t_s, "reason": r.reason, "mahalanobis2": r.mahalanobis2}
            for r in getattr(pred, "rejections", ())
        ],
    }


def _fmt_target(t: CatchTarget) -> str:
    if not t:
        return f"— ({t.reason})"
    assert t.position_m is not None and t.t_s is not None
    x, y, z = t.position_m
    return f"t={t.t_s:.3f} s  ({x:+.3f}, {y:+.3f}, {z:+.3f}) m"


def print_human(rep: TrackReplay, args: argparse.Namespace) -> None:
    print(f"{args.track}: {len(rep.rows)} rows, method {args.method}, predictor {args.predictor}")
    print(f"{'row':>4} {'t [s]':>8} {'x':>7} {'y':>7} {'z':>7}  used  n  target")
    for i, (r, line) in enumerate(zip(rep.rows, rep.track.lines, strict=True)):
        x, y, z = rep.track.p_C_m[i]
        mark = "yes" if rep.used[i] else ("—" if not r.started else "no")
        print(
            f"{line:>4} {r.t_s:8.3f} {x:7.3f} {y:7.3f} {z:7.3f}  {mark:>4} {r.n_used:>2}  "
            f"{_fmt_target(r.target)}"
        )
    pred = rep.predictor
    if pred.ready:
        c = pred.coefficients()
        print(f"coefficients (τ = t − t0, t0 = {pred.t0:.6f} s, {pred.n_used} points):")
        print(f"  x(τ) = {c['x'][0]:+.4f} τ {c['x'][1]:+.4f}")
        print(f"  y(τ) = {c['y'][0]:+.4f} τ {c['y'][1]:+.4f}")
        print(f"  z(τ) = {c['z'][0]:+.4f} τ² {c['z'][1]:+.4f} τ {c['z'][2]:+.4f}")
    else:
        print(f"no prediction: {pred.n_used} point(s) used, at least 3 needed")
    print(f"catch (now = {rep.t_now_s:.3f} s): {_fmt_target(rep.target)}")


def plot(
    rep: TrackReplay,
    path: str,
    method: str,
    x_offset_m: float = X_OFFSET_M,
    predictor: str = "paper",
) -> Path:
    """The observed rows with the predictions from the first 3 used points and from all, the
    catch point and the catch plane: the one prediction plot
    (:func:`quadcatch.experiments.figures.plot_prediction`, also the demo's)."""
    from quadcatch.experiments.figures import plot_prediction

    def curve(pred: Any) -> Any:
        if pred is None or not pred.ready:
            return None
        return lambda ts: np.array([pred.position(float(t)) for t in ts])

    tr, target = rep.track, rep.target
    t_end = max(target.t_s if target.t_s is not None else rep.t_now_s + 0.2, rep.t_now_s)
    label = f"catch point ({method}, t = {target.t_s:.3f} s)" if target else ""
    return plot_prediction(
        path,
        tr.t_s,
        tr.p_C_m,
        curve(rep.first_points_predictor(3)),
        curve(rep.predictor),
        used=rep.used,
        x_offset_m=x_offset_m,
        catch_point_C_m=target.position_m if target else None,
        catch_label=label,
        t_end_s=t_end,
        title=f"{tr.path or 'track'}: {method} method, {predictor} predictor (catch frame C)",
    )


def handle(args: argparse.Namespace) -> int:
    plot_path = _args.output_file(args, "plot", _args.PLOT)
    _args.input_file(args.track, option="TRACK.csv", what="track CSV")
    _args.input_file(args.gmm, option="--gmm", what="reach GMM JSON")
    track = read_track(args.track)
    rep = replay_track(track, _build_estimator(args, len(track)))
    if plot_path is not None:
        plot(rep, str(plot_path), args.method, args.x_offset, args.predictor)  # written atomically
        log(f"plot written to {args.plot}")
    if args.json:
        print_json(result_dict(rep, args))
    else:
        print_human(rep, args)
    return 0
