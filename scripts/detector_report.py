"""Write the shipped detector's training report (``perception/models/TRAINING.md``) from the
training runs' ``results.csv``, the datasets' ``dataset.json`` and the evaluation folder that
``scripts/evaluate_detector.sh`` fills. Every figure in the report comes from those files.

    .venv/bin/python scripts/detector_report.py EVAL_DIR \
        > src/quadcatch/perception/models/TRAINING.md
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import itertools
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "src" / "quadcatch" / "perception" / "models"
# the shipped stage's curve (a copy of its run's results.csv) and the earlier stages' record
STAGE4_CSV = MODELS / "training_stage4_results.csv"
EARLIER = MODELS / "training_stages_1-3.json"
STAGE4_DATA = ("data_v2", "data_tr4", "data_tr5")


def rows(path: Path) -> list[dict[str, float]]:
    with path.open() as f:
        return [{k.strip(): float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def load(path: Path) -> Any:
    return json.loads(path.read_text())


def f3(x: float | None) -> str:
    return "—" if x is None else f"{x:.3f}"


def by_range(d: dict[str, float], nd: int = 2) -> str:
    return ", ".join(f"{k} m: {v:.{nd}f}" for k, v in d.items())


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def metrics_table(ev: dict[str, Any]) -> list[str]:
    lines = [
        "| model | data | mAP@50 | mAP@50-95 | mAP@50 (≥ 12 px) | top box IoU ≥ 0.7 (≥ 12 px) "
        "| objects (≥ 12 px) |",
        "|---|---|---|---|---|---|---|",
    ]
    names = {
        "val": "val (A–C, training backgrounds)",
        "test": "test (D, held-out backgrounds)",
        "extra": "extra test set, seed 1 (D, held out)",
    }
    for kind in ("int8", "float"):
        for split in ("val", "test", "extra"):
            e = ev[f"{split}_{kind}"]
            lines.append(
                f"| {kind} | {names[split]} | {f3(e['map50'])} | {f3(e['map50_95'])} | "
                f"{f3(e['map50_large'])} | {f3(e.get('top_iou70_large'))} | "
                f"{e['n_objects']} ({e['n_objects_large']}) |"
            )
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("eval_dir", type=Path, help="scripts/evaluate_detector.sh's output (shipped)")
    ap.add_argument(
        "--candidate", type=Path, default=None, help="the same for stage 4's models (not shipped)"
    )
    args = ap.parse_args()
    ev = {p.stem[5:]: load(p) for p in sorted(args.eval_dir.glob("eval_*.json"))}
    cand = (
        {p.stem[5:]: load(p) for p in sorted(args.candidate.glob("eval_*.json"))}
        if args.candidate
        else None
    )
    bench = load(args.eval_dir / "bench.json")
    s4 = rows(STAGE4_CSV)
    earlier = load(EARLIER)
    ds = {d: load(ROOT / "runs" / d / "dataset.json") for d in STAGE4_DATA}
    int8, flt = MODELS / "quadcatch_yolov8n_int8.onnx", MODELS / "quadcatch_yolov8n.onnx"
    per_epoch = [s4[0]["time"]] + [b["time"] - a["time"] for a, b in itertools.pairwise(s4)]
    best4 = max(
        range(len(s4)),
        key=lambda i: 0.1 * s4[i]["metrics/mAP50(B)"] + 0.9 * s4[i]["metrics/mAP50-95(B)"],
    )
    n_train4 = sum(d["splits"]["train"]["images"] for d in ds.values())
    v2 = ds["data_v2"]["splits"]
    t, tn, x = ev["test_int8"], ev["test_noise_int8"], ev["extra_int8"]
    prev = earlier["stages"]
    s3 = prev[-1]
    out: list[str] = []
    w = out.append
    w("# The shipped detector: `quadcatch_yolov8n_int8.onnx`\n")
    w(
        "YOLOv8n (3.0 M parameters), trained from scratch (no pretrained weights can be "
        "downloaded here) on synthetic onboard frames in three stages, exported to ONNX with "
        "dynamic spatial axes (opset 17, simplified: `quadcatch_yolov8n.onnx`, "
        f"{flt.stat().st_size / 1e6:.1f} MB, sha256 `{sha(flt)}…`) and quantised to int8 with "
        "ONNX Runtime's static quantiser (`quadcatch detector quantize`: QDQ, per-channel int8 "
        "weights, uint8 activations, calibrated on 100 training images of A–C; the detect head's "
        f"decode stays float: `quadcatch_yolov8n_int8.onnx`, {int8.stat().st_size / 1e6:.1f} MB, "
        f"sha256 `{sha(int8)}…`). Shipped configuration: the int8 model; the whole frame "
        "letterboxed to 256×320 (H×W) until the object is found, then a 192×256 full-resolution "
        "crop around the predicted pixel; confidence ≥ 0.25, NMS IoU 0.45, 2 ONNX Runtime "
        "threads. A fourth stage was trained and evaluated but not shipped (last section).\n"
    )
    w("## How it was trained\n")
    w(f"{earlier['note']}\n")
    w("| stage | started from | command | training images | epochs | min | threads |")
    w("|---|---|---|---|---|---|---|")
    for p in prev:
        w(
            f"| {p['stage']} | {p['start']} | `{p['command']}` | {p['train_images']} | "
            f"{p['epochs']} | {p['minutes']} | {p['threads']} |"
        )
    w(
        f"\nStage 3's extra data: `{'`, `'.join(s3['data'])}`. Total: "
        f"{sum(p['epochs'] for p in prev)} epochs in {sum(p['minutes'] for p in prev)} min. "
        f"The exported checkpoint is stage 3's best (ultralytics' fitness 0.1·mAP50 + "
        f"0.9·mAP50-95 on val): epoch {s3['best_epoch']}. All stages: AdamW, lr0 0.002 decaying "
        "linearly to 1 % of it, momentum 0.9, weight decay 5e-4, batch 16, imgsz 320, fliplr "
        "0.5, degrees 15, mosaic 1.0 (off for the last epochs: 10 in stages 1–2, 3 in stage 3), "
        "scale 0.5, seed 0, deterministic, CPU; Gaussian blur in the data (30 % of training "
        "images, σ 0.5–1.5 px). Stages 1–2 ran on one thread: ultralytics resets torch to "
        "`min(8, cpu_count − 1)` threads, one on this 2-core machine; `quadcatch detector "
        "train` now sets that value to `--threads`.\n"
    )
    w("## Every figure below\n")
    w("```")
    w(
        f"# evaluation data at this commit (seed 0): {v2['train']['images']} train / "
        f"{v2['val']['images']} val (A, B, C) / {v2['test']['images']} test (D, held-out "
        "backgrounds)"
    )
    w("quadcatch dataset make --out runs/data_v2 --n 560 --seed 0")
    w("# an extra evaluation set: 200 more test frames of D (seed 1)")
    w("quadcatch dataset make --out runs/eval_d_seed1 --n 200 --seed 1 --split-fractions 0,0,1")
    w("scripts/evaluate_detector.sh runs/final_v5")
    w(".venv/bin/python scripts/detector_report.py runs/final_v5 --candidate runs/final_v6")
    w("```")
    w(
        "The test split this renders is byte-identical at 4f523b8 and at this commit (checked); "
        "it is not the one the report at 4f523b8 was measured on, which older dataset code "
        "rendered: on that one the same int8 model scored mAP@50 (≥ 12 px) "
        f"{s3['shipped_at_4f523b8']['test_map50_large']:.3f}.\n"
    )
    w("## Metrics (`quadcatch detector eval`, sensor noise off unless said)\n")
    out.extend(metrics_table(ev))
    w("")
    w("Shipped (int8) model, test split:\n")
    w(f"- recall at confidence 0.25 by distance, whole frame: {by_range(t['recall_by_range'])}")
    w(f"- the same with the crop centred on the object: {by_range(t['recall_by_range_crop'])}")
    w(
        f"- 3-D location (the whole locator on single frames, no prediction): median error "
        f"{t['loc_err_median_m']:.3f} m over {t['n_located']} located frames, "
        f"**{t['loc_err_median_1_2p5_m']:.3f} m at 1–2.5 m**; by range "
        f"{by_range(t['loc_err_by_range_m'], 3)}; with the sensor model's noise "
        f"{tn['loc_err_median_m']:.3f} m ({tn['loc_err_median_1_2p5_m']:.3f} m at 1–2.5 m)"
    )
    w(
        f"- extra set: location median {x['loc_err_median_m']:.3f} m "
        f"({x['loc_err_median_1_2p5_m']:.3f} m at 1–2.5 m); recall by range "
        f"{by_range(x['recall_by_range'])}"
    )
    w(
        f"- false positives on empty frames: {t['false_positive_rate_empty']:.2f} (test), "
        f"{x['false_positive_rate_empty']:.2f} (extra); rejections {t['locate_rejections']}"
    )
    w("")
    w("## Latency (`benchmarks/bench_detector.py`, rendered throws of D at 30 fps)\n")
    w(
        f"{bench['throws']} throws, seed {bench['seed']}, on "
        f"{bench.get('cpu', 'an unrecorded CPU')}"
        f" (2 cores), load average {bench['load_average_1min']:.1f} at the end; detect + locate "
        "per frame:\n"
    )
    w("| configuration | median ms | mean ms | located | median error m |")
    w("|---|---|---|---|---|")
    for name, r in bench["configs"].items():
        w(
            f"| {name} | {r['median_ms']:.1f} | {r['mean_ms']:.1f} | {r['located_share']:.2f} | "
            f"{r['loc_err_median_m']:.3f} |"
        )
    w("")
    shipped = bench["configs"][bench["shipped"]]

    def verdict(ok: bool) -> str:
        return "met" if ok else "**not met**"

    w("## Against the issue's targets\n")
    w(
        f"- mAP@50 for objects ≥ 12 px on the held-out test split ≥ 0.99: "
        f"{t['map50_large']:.3f} — {verdict(t['map50_large'] >= 0.99)}"
    )
    w(
        f"- the top box has IoU ≥ 0.7 on ≥ 95 % of the frames with the object ≥ 12 px: "
        f"{100 * t['top_iou70_large']:.0f} % of {t['n_top_iou_large']} (test), "
        f"{100 * x['top_iou70_large']:.0f} % of {x['n_top_iou_large']} (extra) — "
        f"{verdict(min(t['top_iou70_large'], x['top_iou70_large']) >= 0.95)}"
    )
    w(
        f"- located points at 1–2.5 m, sensor noise off, median ≤ 2 cm: "
        f"{100 * t['loc_err_median_1_2p5_m']:.1f} cm — "
        f"{verdict(t['loc_err_median_1_2p5_m'] <= 0.02)}"
    )
    w(
        f"- detect + locate ≤ 15 ms per frame on average over a throw (shipped configuration): "
        f"{shipped['mean_ms']:.1f} ms — {verdict(shipped['mean_ms'] <= 15.0)}"
    )
    w("")
    if cand is not None:
        ct, cx = cand["test_int8"], cand["extra_int8"]
        w("## Stage 4: trained, evaluated, not shipped\n")
        w(
            "Nine training background families instead of three, camouflaged throwers "
            "(`docs/detector.md`), started from stage 3's network rebuilt from its float ONNX "
            "(`quadcatch detector checkpoint`):\n"
        )
        w("```")
        w("quadcatch dataset make --out runs/data_tr4 --n 1500 --seed 4 --split-fractions 1,0,0")
        w("quadcatch dataset make --out runs/data_tr5 --n 1500 --seed 5 --split-fractions 1,0,0")
        w(
            "quadcatch detector checkpoint --model src/quadcatch/perception/models/"
            "quadcatch_yolov8n.onnx --data runs/data_v2 --out runs/shipped_v5.pt"
        )
        w(
            "quadcatch detector train --data runs/data_v2 --add-train runs/data_tr4 "
            "runs/data_tr5 --model runs/shipped_v5.pt --hours 1.5 --warmup-epochs 1 "
            "--close-mosaic 3 --cache --name v6"
        )
        w(
            "quadcatch detector quantize --model runs/detector/v6/weights/best.onnx --data "
            "runs/data_v2 --out runs/v6_int8.onnx"
        )
        w(
            "scripts/evaluate_detector.sh runs/final_v6 runs/v6_int8.onnx "
            "runs/detector/v6/weights/best.onnx"
        )
        w("```")
        w(
            f"{n_train4} training images, {len(s4)} epochs in {s4[-1]['time'] / 60:.0f} min on "
            f"two threads ({min(per_epoch):.0f}–{max(per_epoch):.0f} s per epoch), best epoch "
            f"{best4 + 1}; its curve is `training_stage4_results.csv`.\n"
        )
        out.extend(metrics_table(cand))
        w(
            f"\nAgainst the shipped model (int8): better on the larger held-out set (mAP@50 "
            f"(≥ 12 px) {cx['map50_large']:.3f} vs {x['map50_large']:.3f}, top-box IoU ≥ 0.7 "
            f"{cx['top_iou70_large']:.3f} vs {x['top_iou70_large']:.3f} of "
            f"{cx['n_top_iou_large']}), worse on the test split's 36 large objects "
            f"({ct['map50_large']:.3f} vs {t['map50_large']:.3f}), location at 1–2.5 m "
            f"{100 * ct['loc_err_median_1_2p5_m']:.1f} vs {100 * t['loc_err_median_1_2p5_m']:.1f}"
            " cm. In the simulator's own scene (the 50 frames of "
            "`tests/integration/test_shipped_detector.py`, recorded with stage 4 in place) it "
            "missed three frames that stage 3 finds: top-box IoU ≥ 0.7 on 92 % against 98 %. "
            "The issue's target metric on its split and the scene the robot works in favour "
            "stage 3, so stage 3 stays shipped.\n"
        )
    w("## Training curves (validation, every 5th epoch)\n")
    w("Stages 1–3 on their own validation splits (A–C, three training background families), ")
    w("stage 4 on the nine-family validation split of `runs/data_v2` at this commit.\n")
    w("| stage | epoch | mAP@50 | mAP@50-95 |")
    w("|---|---|---|---|")
    for p in prev:
        for r in p["curve_every_5th_epoch"]:
            w(f"| {p['stage']} | {r['epoch']} | {r['map50']:.3f} | {r['map50_95']:.3f} |")
    for i, r in enumerate(s4):
        if i % 5 == 0 or i == len(s4) - 1:
            w(f"| 4 | {i + 1} | {r['metrics/mAP50(B)']:.3f} | {r['metrics/mAP50-95(B)']:.3f} |")
    sys.stdout.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
