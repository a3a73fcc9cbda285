"""``quadcatch replay LOG`` — re-run estimation and selection on a logged episode and report how
the targets differ (how to try another predictor or catch method on recorded throws)."""

from __future__ import annotations

import argparse

from quadcatch.cli import _args
from quadcatch.cli._common import print_json
from quadcatch.cli._options import add_option


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="re-run prediction + catch-point selection on an episode log",
        description="Feeds the logged measurements, at the ticks they became usable, through "
        "the throw-start trigger, a predictor and a catch method, and compares the targets "
        "with the logged ones. With the logged settings the targets are reproduced exactly.",
    )
    p.add_argument("log", type=_args.path, help="episode log written by `quadcatch catch --log`")
    add_option(p, "--method", default=None, help="catch method (default: the logged one)")
    add_option(p, "--predictor", default=None, help="predictor (default: the logged one)")
    add_option(p, "--gmm", default=None, help="reach GMM for --method gmm (default: logged)")
    p.add_argument("--per-frame", action="store_true", help="include per-frame differences")
    add_option(p, "--json", help="print one JSON object on stdout")
    p.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:
    from quadcatch.catching.episode_log import read_log
    from quadcatch.catching.replay import replay

    _args.input_file(args.log, option="log", what="episode log")
    _args.input_file(args.gmm, option="--gmm", what="reach GMM JSON")
    log = read_log(args.log)
    rep = replay(log, method=args.method, predictor=args.predictor, gmm_path=args.gmm)
    d = rep.to_dict()
    if not args.per_frame:
        d.pop("per_frame")
    if args.json:
        print_json(d)
        return 0
    s = rep.settings
    print(f"{args.log}: {rep.n_frames} frames; logged {s['logged_method']}/"
          f"{s['logged_predictor']}, replayed {s['method']}/{s['predictor']}")  # fmt: skip
    print(f"  targets: {rep.n_targets_logged} logged, {rep.n_targets_replayed} replayed, "
          f"{rep.n_presence_diff} frames where only one had a target")  # fmt: skip
    print(f"  largest difference: {rep.max_position_diff_m * 100:.2f} cm, "
          f"{rep.max_time_diff_s * 1000:.1f} ms; identical: {rep.exact}")  # fmt: skip
    for name, t in (("logged", rep.final_logged), ("replayed", rep.final_replayed)):
        if t is not None:
            p = ", ".join(f"{v:.3f}" for v in t["position_m"])
            print(f"  {name} target when the feet closed: ({p}) m at {t['t_s']:.3f} s")
    return 0
