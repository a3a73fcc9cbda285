"""``quadcatch dataset make`` — render a YOLO-format detector dataset from the simulator."""

from __future__ import annotations

import argparse
from typing import Any

from quadcatch.cli import _args
from quadcatch.cli._common import ProgressBars, print_json
from quadcatch.cli._options import add_option
from quadcatch.errors import InputError


def register(sub: Any) -> None:
    from quadcatch.detector_tools.dataset import DatasetConfig as D  # one source of the defaults

    fr = ",".join(f"{v:g}" for v in D.split_fractions)
    p = sub.add_parser("dataset", help="synthetic detector datasets (YOLO format)")
    dsub = p.add_subparsers(dest="dataset_command", metavar="SUBCOMMAND")
    dsub.required = True
    m = dsub.add_parser(
        "make",
        help="render onboard frames of simulated throws into a YOLO dataset (train/val/test)",
        description="Render domain-randomised onboard frames of thrown boxes and write a dataset "
        "in the YOLO format (data.yaml, one class 'box'). Train/val show the training objects, "
        "test only the held-out objects against held-out backgrounds.",
    )
    m.add_argument("--out", required=True, help="dataset folder (new or empty)")
    m.add_argument(
        "--n",
        type=_args.integer(1, 1_000_000),
        default=D.n_images,
        help="images over all splits (default %(default)s)",
    )
    add_option(m, "--seed", default=D.seed, help="dataset seed (default %(default)s)")
    add_option(
        m, "--objects", default=",".join(D.objects), help="train/val objects (default %(default)s)"
    )
    m.add_argument(
        "--test-objects",
        default=",".join(D.test_objects),
        help="test objects (default %(default)s)",
    )
    m.add_argument(
        "--imgsz",
        type=_args.integer(32, 1920),
        default=D.imgsz,
        help="long side of train/val images [px] (default %(default)s)",
    )
    m.add_argument(
        "--frame-size",
        type=_args.size_wh(max_px=1920, min_px=32),
        default=(D.width, D.height),
        help=f"rendered camera frame WxH [px] (default {D.width}x{D.height}, the onboard camera's)",
    )
    m.add_argument(
        "--split-fractions",
        default=fr,
        help="shares of train,val,test (default %(default)s; 0,0,1 = a test-only set)",
    )
    m.add_argument(
        "--backgrounds",
        default=None,
        help="comma-separated training families for the re-textured train/val scenes, or 'all' "
        "(default: the nine of detector_tools.appearance.TRAIN_BACKGROUNDS; 'all' adds grid, "
        "sectors, zigzag, hexagons, mixture); the test split always draws the held-out families",
    )
    for flag, field, what in _SHARES:
        m.add_argument(
            flag,
            type=_args.real(0.0, 1.0),
            default=getattr(D, field),
            help=f"share of {what} (default %(default)s)",
        )
    add_option(m, "--json", help="print the summary as one JSON object")
    m.set_defaults(func=handle_make)


#: the dataset's share options: flag, DatasetConfig field, what the share is of
_SHARES: tuple[tuple[str, str, str], ...] = (
    ("--scene-fraction", "scene_fraction", "train/val scenes keeping the simulator's own textures"),
    ("--empty-fraction", "empty_fraction", "frames without the object"),
    (
        "--object-camouflage",
        "object_camouflage_fraction",
        "re-textured train/val scenes printing the object with a patch of its own floor or wall "
        "texture",
    ),
    (
        "--moving-empty",
        "moving_empty_fraction",
        "train/val empty frames with the thrower's empty hand mid-throw instead of at rest",
    ),
)


def _parse_backgrounds(text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    if text.strip().lower() == "all":
        from quadcatch.detector_tools.appearance import ALL_TRAIN_BACKGROUNDS, SCENE_BACKGROUND

        return tuple(f for f in ALL_TRAIN_BACKGROUNDS if f != SCENE_BACKGROUND)
    return tuple(p.strip().lower() for p in text.split(",") if p.strip())


def handle_make(args: argparse.Namespace) -> int:
    from quadcatch.detector_tools.dataset import DatasetConfig, make_dataset, parse_objects

    w, h = args.frame_size
    from quadcatch.fileio import check_output_dir

    check_output_dir(args.out, option="--out")
    try:
        fr = tuple(float(v) for v in args.split_fractions.split(","))
    except ValueError:
        raise InputError(
            "--split-fractions must be three numbers like 0.7,0.15,0.15, "
            f"got {args.split_fractions!r}"
        ) from None
    if len(fr) != 3:
        raise InputError(f"--split-fractions needs three shares, got {args.split_fractions!r}")
    cfg = DatasetConfig(
        n_images=args.n,
        seed=args.seed,
        objects=parse_objects(args.objects),
        test_objects=parse_objects(args.test_objects),
        imgsz=args.imgsz,
        width=w,
        height=h,
        split_fractions=(fr[0], fr[1], fr[2]),
        backgrounds=_parse_backgrounds(args.backgrounds),
        **{field: getattr(args, flag[2:].replace("-", "_")) for flag, field, _ in _SHARES},
    )

    with ProgressBars("image") as bars:
        summary = make_dataset(
            cfg, args.out, progress=lambda split, done, n: bars.update(f"dataset {split}", done, n)
        )
    if args.json:
        print_json(summary)
    else:
        for split, s in summary["splits"].items():
            if s["images"] == 0:
                continue
            print(
                f"{split}: {s['images']} images ({s['with_object']} with the object, "
                f"{s['empty']} empty; {s['ambiguous_skipped']} ambiguous frames skipped), "
                f"objects {','.join(s['objects'])}"
            )
        print(f"wrote {summary['data_yaml']} in {summary['seconds']:.0f} s")
    return 0
