"""``quadcatch demos collect|fit`` — catch demonstrations by a simulated operator, and the reach
mixture of the GMM method fitted to them (seed paper Sec. III-D1, method 3)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from quadcatch.catching.controller_config import T_THRESH_PAPER_CONTROLLER_S
from quadcatch.cli import _args
from quadcatch.cli._common import ProgressBars, dumps, print_json
from quadcatch.cli._options import add_option
from quadcatch.fileio import atomic_path, file_lock


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("demos", help="catch demonstrations and the reach GMM")
    dsub = parser.add_subparsers(dest="demos_command", metavar="WHAT")
    dsub.required = True

    c = dsub.add_parser(
        "collect",
        help="throws at objects A–C caught by an operator that knows the true trajectory",
        description="Aims are drawn over the whole closed-feet workspace; the operator picks a "
        "catch point on the true path, preferring points near the centre between the feet "
        "(Gaussian preference, σ = --preference m), and closes with the catching controller. "
        "The catch positions of successful catches are written as CSV (frame C, metres).",
    )
    c.add_argument("--n", type=_args.integer(1, 100_000), default=100,
                   help="successful demonstrations to keep")  # fmt: skip
    add_option(c, "--seed", default=0, help="collection seed")
    c.add_argument(
        "--out", type=_args.path, default=Path("out/demos/demos.csv"), help="CSV to write"
    )
    add_option(c, "--objects", default="A,B,C", help="training objects (default %(default)s)")
    c.add_argument("--preference", type=_args.real(0.0, 0.5, lo_open=True, unit="m"), default=0.05,
                   help="σ of the operator's preference for the nominal centre [m]")  # fmt: skip
    add_option(c, "--t-thresh", default=None,
               help="closing threshold [s], published or tuned (default: the paper "
               f"controller's own, {T_THRESH_PAPER_CONTROLLER_S} s)")  # fmt: skip
    c.add_argument("--max-attempts", type=_args.integer(1, 1_000_000), default=None,
                   help="stop after this many throws")  # fmt: skip
    add_option(c, "--json", help="print one JSON object on stdout")
    _args.add_force(c)
    c.set_defaults(func=handle_collect)

    f = dsub.add_parser(
        "fit",
        help="fit the reach GMM (EM, K by BIC) to demonstrations and write its JSON",
    )
    f.add_argument("--csv", type=_args.path, default=Path("out/demos/demos.csv"), help="demos CSV")
    f.add_argument("--out", type=_args.path, default=Path("out/demos/reach_gmm.json"),
                   help="GMM JSON to write")  # fmt: skip
    f.add_argument("--k-max", type=_args.integer(1, 20), default=None,
                   help="largest K tried (default 6)")  # fmt: skip
    add_option(f, "--seed", default=0, help="EM initialisation seed")
    f.add_argument("--position", default="pick", choices=("pick", "catch", "final"),
                   help="which position of each catch to fit (default %(default)s)")  # fmt: skip
    add_option(f, "--plot", default=None, help="Fig. 6-like plot (PNG)")
    add_option(f, "--json", help="print one JSON object on stdout")
    _args.add_force(f)
    f.set_defaults(func=handle_fit)


def handle_collect(args: argparse.Namespace) -> int:
    from quadcatch.catching.demonstrations import write_csv
    from quadcatch.catching.settings import parse_t_thresh
    from quadcatch.experiments.demonstrations import OperatorPolicy, collect_demos
    from quadcatch.experiments.tuning import check_objects

    objects = list(check_objects(_args.objects(args.objects)))
    tt = None if args.t_thresh is None else parse_t_thresh(args.t_thresh)
    csv_out = _args.output_file(args, "out", _args.CSV)
    assert csv_out is not None  # every check made: the lock below makes the folder

    def progress(kept: int, tried: int, n: int) -> None:
        bars.update("demos collect", kept, n, throws=tried)

    # the lock is on --out's folder itself: nothing is left beside the CSV
    with file_lock(csv_out, what="demos collect"), ProgressBars("demo") as bars:
        rep = collect_demos(
            args.n,
            args.seed,
            policy=OperatorPolicy(preference_m=args.preference),
            objects=objects,
            t_thresh_s=tt,
            max_attempts=args.max_attempts,
            progress=progress,
        )
        with atomic_path(csv_out) as tmp:
            write_csv(rep.demos, tmp)
    path = csv_out
    out = {
        "csv": str(path),
        "kept": len(rep.demos),
        "attempts": rep.attempts,
        "success_rate": len(rep.demos) / max(rep.attempts, 1),
        "reasons": rep.reasons,
        "settings": rep.settings,
    }
    if args.json:
        print_json(out)
    else:
        print(f"kept {len(rep.demos)} of {rep.attempts} throws → {path}")
        print(f"failures: {rep.reasons}")
    return 0


def handle_fit(args: argparse.Namespace) -> int:
    from quadcatch.catching.demonstrations import file_sha256, fit_demos, plot_fig6, read_csv
    from quadcatch.conventions import GMM_COMPONENTS_MAX
    from quadcatch.sim.episode import EpisodeConfig, get_world

    gmm_out = _args.output_file(args, "out", _args.JSON)
    plot = _args.output_file(args, "plot", _args.PNG)
    assert gmm_out is not None
    pts, _ = read_csv(args.csv, position=args.position)
    ws = get_world(EpisodeConfig(method="plane")).workspace
    rep = fit_demos(
        pts,
        k_max=args.k_max if args.k_max is not None else GMM_COMPONENTS_MAX,
        seed=args.seed,
        workspace=ws,
        source_sha256=file_sha256(args.csv),
        position=args.position,
    )
    with atomic_path(gmm_out) as tmp:
        rep.gmm.save(tmp)
    if plot is not None:
        with atomic_path(plot) as tmp:
            plot_fig6(rep.gmm, pts, tmp, ws)
    out = {
        "gmm": str(args.out),
        "n_points": rep.n_points,
        "position": args.position,
        "selected_k": rep.selected_k,
        "bic": rep.bic,
        "coverage": rep.coverage,
        "weights": rep.gmm.weights.tolist(),
        "means": rep.gmm.means.tolist(),
    }
    if args.json:
        print_json(json.loads(dumps(out)))
    else:
        print(f"{rep.n_points} demonstrations → {args.out} (K = {rep.selected_k} by BIC)")
        print("   K        BIC")
        for r in rep.bic:
            print(f"{int(r['k']):4d}  {r['bic']:10.2f}")
        c = rep.coverage
        extents = ", ".join(f"{a}_extent {c[f'{a}_extent_fraction']:.2f}" for a in "xyz")
        print(f"coverage: fraction_within_radius {c['fraction_within_radius']:.3f} "
              f"({100 * c['radius_m']:.0f} cm), {extents}")  # fmt: skip
    return 0
