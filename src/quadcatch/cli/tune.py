"""``quadcatch tune t-thresh`` — sweep the closing threshold on the training objects A–C and plot
success against it (the seed paper's way of finding t_thresh, Sec. III-D2 / IV)."""

from __future__ import annotations

import argparse
import contextlib
import json
from typing import Any

from quadcatch.cli import _args
from quadcatch.cli._common import ProgressBars, dumps, log, print_json
from quadcatch.cli._options import add_episode_options, add_option, episode_settings
from quadcatch.fileio import atomic_path, atomic_write_text, file_lock, folder_lock

#: the shared episode options of ``tune t-thresh`` (cli/_options.py)
SWEEP_FLAGS = ("--method", "--perception", "--aim", "--gmm", "--controller")


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("tune", help="tune the catching controller (t_thresh sweep)")
    tsub = parser.add_subparsers(dest="tune_command", metavar="WHAT")
    tsub.required = True
    p = tsub.add_parser(
        "t-thresh",
        help="success rate against the closing threshold on objects A–C (never D)",
        description="Runs the same throws at every threshold (paired seeds) and reports the "
        "success rate with its Wilson 95 %% interval; the best threshold is the default "
        "shipped in quadcatch.catching.presets.T_THRESH_TUNED_S.",
    )
    p.add_argument(
        "--values",
        default="0.05:0.15:0.01",
        help="thresholds [s]: start:stop:step or a comma list (default %(default)s)",
    )
    p.add_argument(
        "--throws",
        type=_args.integer(1, 10_000),
        default=10,
        help="throws per object and threshold",
    )
    add_option(p, "--objects", default="A,B,C", help="training objects (default %(default)s)")
    add_episode_options(p, *SWEEP_FLAGS, method="min-distance")
    add_option(p, "--workers", default=1, help="processes (default %(default)s: serially here)")
    _args.add_backend(p)
    add_option(p, "--seed", default=0, help="sweep seed")
    p.add_argument("--out", type=_args.path, help="write the sweep as JSON here")
    add_option(p, "--plot", help="write the success-vs-t_thresh plot here (PNG)")
    add_option(p, "--json", help="print one JSON object on stdout")
    _args.add_force(p)
    p.set_defaults(func=handle_t_thresh)
    _register_strategy(tsub)


def _register_strategy(tsub: argparse._SubParsersAction) -> None:
    """``quadcatch tune strategy``: the Optuna search of the closing strategy on A–C."""
    s = tsub.add_parser(
        "strategy",
        help="search the closing strategy's parameters on A–C with Optuna (never D)",
        description="Optuna's TPE over the strategy's parameters "
        "(quadcatch.experiments.strategy_search.SPACE), each trial scored on the same paired "
        "throws of A, B, C on the contact ensemble, in two stages with pruning. Resumable "
        "(an SQLite study in --out); writes summary.json there. Needs the [tune] extra.",
    )
    s.add_argument("--trials", type=_args.integer(1, 10_000), default=60,
                   help="trials in all (default %(default)s)")  # fmt: skip
    s.add_argument("--throws", type=_args.integer(2, 10_000), default=20,
                   help="throws per object and trial, even (default %(default)s)")  # fmt: skip
    add_option(s, "--seed", default=1900, help="search seed (default %(default)s)")  # fmt: skip
    add_option(s, "--objects", default="A,B,C", help="training objects (default %(default)s)")
    s.add_argument(
        "--arrival-offsets-ms", type=_offsets_ms, default=(0.0,), metavar="MS[,MS...]",
        help="catch every throw once per offset of the predicted arrival handed to the "
        "controller and score the mean (e.g. -10,0,10: a search for a wide timing window; "
        "default 0)",
    )  # fmt: skip
    s.add_argument(
        "--independent-objects", action="store_true",
        help="each object its own throws instead of the same throws for every object",
    )  # fmt: skip
    s.add_argument(
        "--start-from-shipped", action="store_true",
        help="enqueue the shipped catch strategy's parameters as the first trial",
    )  # fmt: skip
    add_episode_options(s, "--method", "--perception")
    add_option(s, "--workers", default=2, help="processes (default %(default)s)")  # fmt: skip
    _args.add_backend(s)
    s.add_argument(
        "--out", type=_args.path, required=True, help="folder for study.db, summary.json"
    )
    add_option(s, "--json", help="print the summary as JSON")
    s.set_defaults(func=handle_strategy)


def _offsets_ms(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"offsets are milliseconds, comma-separated (e.g. -10,0,10), got {text!r}"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError(f"give at least one offset in ms, got {text!r}")
    return values


def handle_t_thresh(args: argparse.Namespace) -> int:
    from quadcatch.experiments.tuning import check_sweep, parse_values, plot_sweep, sweep_t_thresh

    backend = _args.backend(args)
    values = parse_values(args.values)
    objects = list(_args.objects(args.objects))
    out_json = _args.output_file(args, "out", _args.JSON)
    plot = _args.output_file(args, "plot", _args.PNG)
    episode: dict[str, Any] = episode_settings(args, *SWEEP_FLAGS)
    _args.input_file(args.gmm, option="--gmm", what="reach GMM JSON")  # given, so it must be there
    check_sweep(values, throws_per_object=args.throws, objects=objects, episode=episode)

    # the lock is on --out's folder itself: nothing is left beside the file
    lock = file_lock(out_json, what="tune") if out_json else contextlib.nullcontext()
    with lock:
        with ProgressBars("episode") as bars:
            res = sweep_t_thresh(
                values,
                throws_per_object=args.throws,
                seed=args.seed,
                objects=objects,
                episode=episode,
                progress=lambda done, total: bars.update("tune t-thresh", done, total),
                backend=backend,
            )
        out = res.to_dict()
        if out_json is not None:
            atomic_write_text(out_json, json.dumps(json.loads(dumps(out)), indent=1) + "\n")
        if plot is not None:
            with atomic_path(plot) as tmp:
                plot_sweep(res, str(tmp))
    if args.json:
        print_json(out)
    else:
        print("t_thresh [s]  successes  rate   Wilson 95 %")
        for r in res.rows:
            print(f"{r.t_thresh_s:10.3f}  {r.successes:4d}/{r.n:<4d}  {r.success_rate:5.2f}  "
                  f"[{r.ci95[0]:.2f}, {r.ci95[1]:.2f}]")  # fmt: skip
        print(f"best t_thresh: {res.best_t_thresh_s:.3f} s")
    return 0


def handle_strategy(args: argparse.Namespace) -> int:
    from quadcatch.errors import InputError
    from quadcatch.experiments import strategy_search as ss

    try:
        import optuna  # noqa: F401
    except ImportError:  # pragma: no cover - optuna missing
        raise InputError("tune strategy needs optuna: pip install 'quadcatch[tune]'") from None
    objects = _args.objects(args.objects)
    backend = _args.backend(args)
    cfg = ss.SearchConfig(
        trials=args.trials, throws_per_object=args.throws, seed=args.seed, objects=objects,
        episode={"method": args.method, "perception": args.perception}, workers=args.workers,
        arrival_offsets_ms=args.arrival_offsets_ms, independent_objects=args.independent_objects,
        start_params=ss.shipped_params() if args.start_from_shipped else None,
    )  # fmt: skip
    from quadcatch.fileio import check_output_dir

    check_output_dir(
        args.out, option="--out", force=False, reusable=lambda p: (p / "study.db").is_file()
    )
    with folder_lock(args.out, what="strategy search"):
        study = ss.search(cfg, args.out / "study.db", progress=log, backend=backend)
        summary = ss.summarize(study, cfg)
        ss.write_summary(summary, args.out / "summary.json")
    if args.json:
        print_json(summary)
    else:
        b = summary["best"]
        print(f"best trial {b['number']}: {b['successes']}/{b['episodes']}; "
              f"{summary['search']['episodes_spent']} episodes spent")  # fmt: skip
        for k, v in b["params"].items():
            print(f"  {k} = {v:.5g}")
    return 0
