"""Rendering a detector dataset split by split (the writer behind
:func:`quadcatch.detector_tools.dataset.make_dataset`): per split its own generator spawned from
the dataset seed; throws drawn until the split's box and empty frames are filled; frame times
along the flight; each accepted frame stored at the split's size (train/val at ``imgsz``, test
at the camera's), post-processed, optionally blurred, with its YOLO label, its meta row and, for
the test split, its depth."""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from quadcatch.detector_tools.labels import (
    DEPTH_SCALE_M,
    SPLITS,
    Label,
    label_from_mask,
    write_data_yaml,
    yolo_line,
)
from quadcatch.perception.detector import resize_bilinear

if TYPE_CHECKING:
    from quadcatch.detector_tools.dataset import DatasetConfig
    from quadcatch.detector_tools.render import RenderConfig, RenderedFrame, ThrowScene
    from quadcatch.perception.camera import Intrinsics

#: a box (x0, y0, x1, y1) [px]
Box = tuple[float, float, float, float]


# --- the writer ------------------------------------------------------------------------------
def _frame_times(
    cfg: DatasetConfig, rng: np.random.Generator, flight_s: float, hand_s: float
) -> list[float | None]:
    times: list[float | None] = []
    for _ in range(cfg.frames_per_throw):
        r = rng.random()
        if r < cfg.empty_fraction:
            times.append(None)
        elif r < cfg.empty_fraction + cfg.hand_phase_fraction:
            times.append(float(rng.uniform(-hand_s, 0.0)))
        else:
            times.append(float(rng.uniform(0.0, flight_s + 0.02)))
    return times


def _split_draws(cfg: DatasetConfig, split: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(objects, background families) a split draws from: the held-out ones for ``test``."""
    from quadcatch.detector_tools.appearance import (
        SCENE_BACKGROUND,
        TEST_BACKGROUNDS,
        TRAIN_BACKGROUNDS,
    )

    objects = cfg.test_objects if split == "test" else cfg.objects
    if split == "test":
        families = TEST_BACKGROUNDS
    elif cfg.backgrounds is None:
        families = TRAIN_BACKGROUNDS
    else:
        families = (SCENE_BACKGROUND, *cfg.backgrounds)
    return tuple(objects), tuple(families)


def _fit_to_stored(
    rgb: np.ndarray,
    kind: str,
    box: Box | None,
    K: Intrinsics,
    cfg: DatasetConfig,
    split: str,
    rng: np.random.Generator,
    stored_hw: tuple[int, int],
    scale: float,
) -> tuple[np.ndarray, Box | None, Intrinsics, str]:
    """(image, box, intrinsics, mode) as stored: the full frame for ``test``; else a
    full-resolution crop around the box (``crop_fraction`` of the boxes that fit) or the frame
    resized to the training width — the box and the intrinsics follow."""
    stored_h, stored_w = stored_hw
    mode = "full"
    if split == "test":
        img = rgb
    elif (
        kind == "box"
        and box is not None
        and rng.random() < cfg.crop_fraction
        and box[2] - box[0] <= stored_w
        and box[3] - box[1] <= stored_h
    ):
        mode = "crop"
        lo_x = max(0.0, box[2] - stored_w)
        hi_x = min(box[0], cfg.width - stored_w)
        lo_y = max(0.0, box[3] - stored_h)
        hi_y = min(box[1], cfg.height - stored_h)
        x0 = int(np.floor(rng.uniform(lo_x, max(lo_x, hi_x))))
        y0 = int(np.floor(rng.uniform(lo_y, max(lo_y, hi_y))))
        img = rgb[y0 : y0 + stored_h, x0 : x0 + stored_w]
        box = (box[0] - x0, box[1] - y0, box[2] - x0, box[3] - y0)
        K = dataclasses.replace(K, ppx=K.ppx - x0, ppy=K.ppy - y0)
        K = dataclasses.replace(K, width=stored_w, height=stored_h)
    else:
        img = resize_bilinear(rgb, (stored_h, stored_w))
        if box is not None:
            box = (box[0] * scale, box[1] * scale, box[2] * scale, box[3] * scale)
        K = dataclasses.replace(
            K,
            fx=K.fx * scale,
            fy=K.fy * scale,
            ppx=(K.ppx + 0.5) * scale - 0.5,
            ppy=(K.ppy + 0.5) * scale - 0.5,
            width=stored_w,
            height=stored_h,
        )
    return img, box, K, mode


def _frame_record(
    where: tuple[str, str, str, str],
    how: tuple[str, float, float | None],
    lab: Label,
    box: Box | None,
    t: float | None,
    frame: RenderedFrame,
    scene: ThrowScene,
    K: Intrinsics,
    cfg: DatasetConfig,
) -> dict[str, Any]:
    """The frame's line in ``meta/<split>.jsonl``: ``where`` = (split, name, object, background),
    ``how`` = (storage mode, blur σ [px], arm time of a moving empty frame)."""
    split, name, obj, fam = where
    mode, blur, arm_t = how
    p_cam = scene.pose.to_cam(frame.p_C_m)
    record: dict[str, Any] = {
        "image": f"images/{split}/{name}.png",
        "object": obj,
        "background": fam,
        "kind": lab.kind,
        "mode": mode,
        "box_xyxy": list(box) if lab.kind == "box" and box is not None else None,
        "n_visible_px": lab.n_visible_px,
        "visible_fraction": lab.visible_fraction,
        "t_s": None if t is None else t,
        "in_hand": frame.in_hand,
        "distance_m": float(np.linalg.norm(p_cam)) if t is not None else None,
        "z_cam_m": float(p_cam[2]) if t is not None else None,
        "p_C_m": frame.p_C_m.tolist() if t is not None else None,
        "T_C_cam": frame.T_C_cam.tolist(),
        "intrinsics": K.to_dict(),
        "blur_sigma_px": blur,
        "tilt_deg": frame.extra["tilt_deg"],
    }
    if cfg.object_camouflage_fraction > 0.0:
        record["object_camouflaged"] = scene.object_camouflaged
    if cfg.moving_empty_fraction > 0.0:
        record["arm_t_s"] = arm_t
    return record


def render_dataset(
    cfg: DatasetConfig, out: Path, progress: Callable[[str, int, int], None] | None
) -> dict[str, Any]:
    """Render every split into ``out`` (images, labels, meta, the test split's depth) and write
    ``data.yaml`` and ``dataset.json``; returns the summary."""
    from quadcatch.detector_tools.render import RenderConfig

    for sub in ("images", "labels"):
        for split in SPLITS:
            (out / sub / split).mkdir(parents=True, exist_ok=True)
    (out / "meta").mkdir(parents=True, exist_ok=True)
    (out / "depth" / "test").mkdir(parents=True, exist_ok=True)
    rcfg = RenderConfig(width=cfg.width, height=cfg.height)
    t0 = time.perf_counter()
    counts = cfg.split_counts()
    summary: dict[str, Any] = {"splits": {}, "config": _cfg_dict(cfg), "versions": _versions()}
    seqs = np.random.SeedSequence(cfg.seed).spawn(len(SPLITS))
    for split, seq in zip(SPLITS, seqs, strict=True):
        writer = _SplitWriter(cfg, split, out, counts[split], progress)
        summary["splits"][split] = writer.render(np.random.default_rng(seq), rcfg)
    write_data_yaml(out)
    summary["seconds"] = time.perf_counter() - t0
    summary["data_yaml"] = str((out / "data.yaml").resolve())
    (out / "dataset.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


class _SplitWriter:
    """One split's rendering: throws drawn until its box and empty frames are filled, each
    accepted frame written as an image, a YOLO label, a meta row (and, for the test split, a
    depth PNG)."""

    def __init__(
        self,
        cfg: DatasetConfig,
        split: str,
        out: Path,
        n_total: int,
        progress: Callable[[str, int, int], None] | None,
    ) -> None:
        self.cfg, self.split, self.out, self.n_total = cfg, split, out, n_total
        self.progress = progress
        self.n_empty_target = round(n_total * cfg.empty_fraction)
        self.n_box_target = n_total - self.n_empty_target
        self.stored_w = cfg.width if split == "test" else cfg.imgsz
        self.scale = self.stored_w / cfg.width
        self.stored_h = round(cfg.height * self.scale)
        self.n_box = self.n_empty = self.n_ambiguous = self.n_rendered = self.n_throws = 0

    def render(self, rng: np.random.Generator, rcfg: RenderConfig) -> dict[str, Any]:
        """Fill the split from ``rng``; returns its summary row."""
        from quadcatch.detector_tools.appearance import SCENE_BACKGROUND
        from quadcatch.detector_tools.render import ThrowScene

        cfg, split = self.cfg, self.split
        meta_path = self.out / "meta" / f"{split}.jsonl"
        if self.n_total == 0:
            meta_path.write_text("")
            return {"images": 0, "with_object": 0, "empty": 0}
        objects, families = _split_draws(cfg, split)
        with meta_path.open("w") as meta_f:
            while self.n_box < self.n_box_target or self.n_empty < self.n_empty_target:
                if self.n_throws > 20 * self.n_total + 50:
                    raise RuntimeError(
                        f"{split}: could not fill the split after {self.n_throws} throws"
                    )
                self.n_throws += 1
                obj = str(rng.choice(objects))
                if split == "test":
                    fam = str(rng.choice(families))
                else:
                    keep_scene = rng.random() < cfg.scene_fraction
                    fam = SCENE_BACKGROUND if keep_scene else str(rng.choice(families[1:]))
                scene = ThrowScene(
                    rcfg,
                    np.random.default_rng(rng.integers(2**63)),
                    obj,
                    fam,
                    object_camouflage=cfg.object_camouflage_fraction,  # (never on held-out scenes)
                )
                try:
                    self._throw(rng, scene, obj, fam, meta_f)
                finally:
                    scene.close()
        return {
            "images": self.n_box + self.n_empty,
            "with_object": self.n_box,
            "empty": self.n_empty,
            "ambiguous_skipped": self.n_ambiguous,
            "rendered": self.n_rendered,
            "throws": self.n_throws,
            "objects": list(objects),
            "backgrounds": list(families),
        }

    def _throw(
        self, rng: np.random.Generator, scene: ThrowScene, obj: str, fam: str, meta_f: IO[str]
    ) -> None:
        """The frames of one throw: rendered at the drawn times, labelled, kept while their
        kind is still wanted."""
        cfg, split = self.cfg, self.split
        times = _frame_times(cfg, rng, scene.flight_s, scene.hand_phase_s)
        if self.n_box >= self.n_box_target:
            times = [None]
        for t in times:
            # (drawn only when asked for: the default datasets stay as they were)
            arm_t = None
            if (
                t is None
                and split != "test"
                and cfg.moving_empty_fraction > 0.0
                and rng.random() < cfg.moving_empty_fraction
            ):
                arm_t = float(rng.uniform(-scene.hand_phase_s, scene.flight_s))
            frame = scene.render(t, arm_t_s=arm_t)
            self.n_rendered += 1
            lab = label_from_mask(
                frame.mask,
                frame.hull_area_px,
                scale=self.scale,
                min_visible_fraction=cfg.min_visible_fraction,
                min_box_px=cfg.min_box_px,
            )
            if lab.kind == "ambiguous":
                self.n_ambiguous += 1
                continue
            if lab.kind == "box" and self.n_box >= self.n_box_target:
                continue
            if lab.kind == "empty" and self.n_empty >= self.n_empty_target:
                continue
            meta_f.write(json.dumps(self._store(rng, frame, lab, scene, (obj, fam), t, arm_t)))
            meta_f.write("\n")
            if lab.kind == "box":
                self.n_box += 1
            else:
                self.n_empty += 1
            if self.progress is not None:
                self.progress(split, self.n_box + self.n_empty, self.n_total)

    def _store(
        self,
        rng: np.random.Generator,
        frame: RenderedFrame,
        lab: Label,
        scene: ThrowScene,
        obj_fam: tuple[str, str],
        t: float | None,
        arm_t: float | None,
    ) -> dict[str, Any]:
        """Write one accepted frame's image, label (and test depth); returns its meta row."""
        import imageio.v3 as iio

        from quadcatch.detector_tools.appearance import gaussian_blur, post_process

        cfg, split, out = self.cfg, self.split, self.out
        name = f"{split}_{self.n_box + self.n_empty:05d}"
        rgb = post_process(frame.rgb, rng)
        img, box, K, mode = _fit_to_stored(
            rgb, lab.kind, lab.xyxy, frame.intrinsics, cfg, split, rng,
            (self.stored_h, self.stored_w), self.scale,
        )  # fmt: skip
        blur = 0.0
        if split == "train" and rng.random() < cfg.blur_fraction:
            blur = float(rng.uniform(*cfg.blur_sigma_px_range))
            img = gaussian_blur(img, blur)
        iio.imwrite(out / "images" / split / f"{name}.png", img)
        label_text = (
            yolo_line(box, img.shape[1], img.shape[0]) + "\n"
            if lab.kind == "box" and box is not None
            else ""
        )
        (out / "labels" / split / f"{name}.txt").write_text(label_text)
        record = _frame_record(
            (split, name, *obj_fam), (mode, blur, arm_t), lab, box, t, frame, scene, K, cfg
        )
        if split == "test":
            depth_mm = np.clip(np.round(frame.depth_m / DEPTH_SCALE_M), 0, 65535)
            iio.imwrite(out / "depth" / split / f"{name}.png", depth_mm.astype(np.uint16))
            record["depth"] = f"depth/{split}/{name}.png"
        return record


def _versions() -> dict[str, str]:
    """What the rendered bytes depend on besides the seed: the same seed renders other images
    under another MuJoCo, NumPy or OpenGL back-end (the shipped model's first datasets did)."""
    import os
    from importlib.metadata import PackageNotFoundError, version

    import mujoco

    out = {"mujoco": mujoco.__version__, "numpy": np.__version__}
    try:
        out["quadcatch"] = version("quadcatch")
    except PackageNotFoundError:  # a source tree on sys.path, not installed
        out["quadcatch"] = "unknown"
    out["MUJOCO_GL"] = os.environ.get("MUJOCO_GL", "")
    return out


def _cfg_dict(cfg: DatasetConfig) -> dict[str, Any]:
    d = dataclasses.asdict(cfg)
    return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}
