"""Synthetic YOLO-format datasets of thrown boxes, rendered from the simulator's onboard camera.

The seed paper fine-tunes YOLOv8 on 389 annotated images of thrown boxes (Sec. III-B1); here the
images are rendered (:mod:`quadcatch.detector_tools.render`) and the labels are exact
(:mod:`quadcatch.detector_tools.labels`):

* **Labels from segmentation.** The box is the tight box of the object's *visible* pixels in the
  segmentation render, so the thrower's hand or the robot's legs hiding part of it shrink the box
  to what can be seen. The visible fraction is the visible pixel count over the area of the
  unoccluded, unclipped silhouette (the convex hull of the projected corners, exact for a box).
  A frame is labelled when that fraction is at least ``min_visible_fraction`` and the box is at
  least ``min_box_px`` on its shorter side in the stored image; it is an empty frame when no pixel
  of the object is visible; anything in between (a sliver at the border, an object almost hidden
  in the hand, a speck too small to annotate) is *ambiguous* and left out, neither taught as a
  box nor as background.
* **Splits.** ``train`` and ``val`` show the training objects (A, B, C) against the training
  background families; ``test`` shows only the held-out object D against held-out background
  families (the paper's protocol: nothing is tuned on D).
* **Sizes.** Train/val images are stored at the model's training size (long side ``imgsz``): a
  whole frame down-scaled (what the detector sees before it has found the object) or a
  full-resolution window around the object (what its crop mode sees afterwards), so that the
  network learns both scales without ultralytics resizing. Test images are whole frames at the
  camera's resolution with depth and truth (``meta/test.jsonl``, ``depth/test/*.png`` in mm) so
  that ``quadcatch detector eval`` runs the shipped pipeline, detection and location, on them.
* **Augmentation written into the data.** Exposure, white balance, gamma and sensor noise on every
  image; the paper's Gaussian blur on ``blur_fraction`` of the training images (ultralytics' own
  blur needs the optional albumentations package). Flip and rotation are left to ultralytics.
* About ``empty_fraction`` (10 %) frames without the object.

Layout (what ultralytics and Roboflow exports use)::

    DIR/data.yaml                       path, train/val/test image folders, names {0: box}
    DIR/images/{train,val,test}/*.png
    DIR/labels/{train,val,test}/*.txt   "0 cx cy w h" normalised, one line per object
    DIR/meta/{train,val,test}.jsonl     per image: object, distance, box, intrinsics, T_C_cam…
    DIR/depth/test/*.png                uint16 depth [mm] aligned to the test images
    DIR/dataset.json                    the configuration, seed and counts
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Final

import numpy as np

from quadcatch.config import require
from quadcatch.conventions import OBJECTS, TEST_OBJECT, TRAINING_OBJECTS
from quadcatch.detector_tools.labels import (
    SPLITS,
    Label,
    label_from_mask,
    write_data_yaml,
    yolo_line,
)
from quadcatch.errors import ConfigError, InputError
from quadcatch.fileio import LOCK_NAME, folder_lock
from quadcatch.perception.detector import resize_bilinear

DEPTH_SCALE_M: Final[float] = 0.001  # depth PNGs in millimetres (librealsense's depth unit)


@dataclass(frozen=True)
class DatasetConfig:
    """What ``quadcatch dataset make`` renders.

    Attributes:
        n_images: images over all splits.
        seed: the dataset's seed (every draw derives from it).
        objects: objects of the train/val splits (CONTRACT: A, B, C).
        test_objects: objects of the test split (CONTRACT: D only).
        imgsz: long side of the stored train/val images [px] (the model's training size).
        split_fractions: shares of train, val and test.
        empty_fraction: share of frames without the object.
        crop_fraction: share of labelled train/val images that are full-resolution windows.
        scene_fraction: share of train/val scenes that keep the simulator's own textures (the
            rest are re-textured with a training background family); test scenes always draw a
            held-out family.
        backgrounds: the training families that re-texture the other train/val scenes; ``None``
            → ``appearance.TRAIN_BACKGROUNDS`` (the default draw); any of
            ``appearance.ALL_TRAIN_BACKGROUNDS`` but never a held-out test family.
        object_camouflage_fraction: share of re-textured train/val scenes whose object is
            printed with a patch of its own floor or wall texture
            (``appearance.camouflage_patch``); 0 by default, so that recorded commands render
            what they rendered.
        moving_empty_fraction: share of the empty frames (train/val) whose thrower's arm is
            posed mid-throw, hand empty, instead of at rest; 0 by default, likewise.
        frames_per_throw: frames rendered per randomised scene and throw.
        hand_phase_fraction: share of frames drawn from the hand phase.
        blur_fraction: share of training images blurred (the paper's Gaussian blur).
        blur_sigma_px_range: blur σ range [px].
        min_visible_fraction: visible share of the silhouette below which a frame is ambiguous.
        min_box_px: shorter box side in the stored image below which a frame is ambiguous [px].
        width: rendered frame width [px] (the onboard camera's default, sim.render.CameraConfig).
        height: rendered frame height [px].
    """

    n_images: int = 500
    seed: int = 0
    objects: tuple[str, ...] = TRAINING_OBJECTS
    test_objects: tuple[str, ...] = (TEST_OBJECT,)
    imgsz: int = 320
    split_fractions: tuple[float, float, float] = (0.7, 0.15, 0.15)
    empty_fraction: float = 0.10
    crop_fraction: float = 0.4
    scene_fraction: float = 0.35
    backgrounds: tuple[str, ...] | None = None
    object_camouflage_fraction: float = 0.0
    moving_empty_fraction: float = 0.0
    frames_per_throw: int = 4
    hand_phase_fraction: float = 0.25
    blur_fraction: float = 0.3
    blur_sigma_px_range: tuple[float, float] = (0.5, 1.5)
    min_visible_fraction: float = 0.3
    min_box_px: float = 2.0
    width: int = 640
    height: int = 480

    def __post_init__(self) -> None:
        require(
            1 <= self.n_images <= 1_000_000, f"n_images must be 1 … 1 000 000, got {self.n_images}"
        )
        require(isinstance(self.seed, int) and self.seed >= 0, f"seed must be ≥ 0, got {self.seed}")
        require(
            32 <= self.width <= 1920 and 32 <= self.height <= 1080,
            f"the frame size must be within 32x32 … 1920x1080, got {self.width}x{self.height}",
        )
        for name in ("objects", "test_objects"):
            objs = getattr(self, name)
            require(len(objs) > 0, f"{name} must name at least one object")
            bad = [o for o in objs if o not in OBJECTS]
            require(
                not bad,
                f"{name}: unknown object(s) {bad}; choose from {', '.join(sorted(OBJECTS))}",
            )
        leak = set(self.objects) & set(self.test_objects)
        require(not leak, f"objects {sorted(leak)} are in both training and test; keep D for test")
        require(
            32 <= self.imgsz <= 1920 and self.imgsz % 32 == 0,
            f"imgsz must be a multiple of 32 in 32 … 1920, got {self.imgsz}",
        )
        fr = self.split_fractions
        require(
            len(fr) == 3 and all(f >= 0 for f in fr) and abs(sum(fr) - 1.0) < 1e-9,
            f"split_fractions must be three shares summing to 1, got {fr}",
        )
        for name in (
            "empty_fraction",
            "crop_fraction",
            "scene_fraction",
            "object_camouflage_fraction",
            "moving_empty_fraction",
            "hand_phase_fraction",
            "blur_fraction",
        ):
            v = getattr(self, name)
            require(0.0 <= v <= 1.0, f"{name} must be in [0, 1], got {v}")  # (NaN fails too)
        require(self.empty_fraction < 1.0, "empty_fraction must leave room for the object")
        if self.backgrounds is not None:
            from quadcatch.detector_tools.appearance import (
                ALL_TRAIN_BACKGROUNDS,
                SCENE_BACKGROUND,
                TEST_BACKGROUNDS,
            )

            allowed = [f for f in ALL_TRAIN_BACKGROUNDS if f != SCENE_BACKGROUND]
            held = sorted(set(self.backgrounds) & set(TEST_BACKGROUNDS))
            require(
                not held,
                f"backgrounds {held} are held out for the test split; choose from "
                f"{', '.join(allowed)}",
            )
            bad = [f for f in self.backgrounds if f not in allowed]
            require(
                len(self.backgrounds) > 0 and not bad,
                f"unknown background famil(ies) {bad or '(none given)'}; choose from "
                f"{', '.join(allowed)} (the scene's own textures: --scene-fraction)",
            )
        require(self.frames_per_throw >= 1, "frames_per_throw must be ≥ 1")
        require(0.0 < self.min_visible_fraction <= 1.0, "min_visible_fraction must be in (0, 1]")
        require(self.width >= self.imgsz, f"width {self.width} must be ≥ imgsz {self.imgsz}")
        require(self.height > 0, "height must be > 0")

    def split_counts(self) -> dict[str, int]:
        """Images per split: val and test rounded (at least 1 where their share is not 0),
        train the remainder (e.g. ``(0, 0, 1)`` makes a test-only evaluation set)."""
        n_val = round(self.n_images * self.split_fractions[1])
        n_test = round(self.n_images * self.split_fractions[2])
        n_val = max(n_val, 1) if self.split_fractions[1] > 0 else 0
        n_test = max(n_test, 1) if self.split_fractions[2] > 0 else 0
        n_val = min(n_val, self.n_images - n_test)
        return {"train": self.n_images - n_val - n_test, "val": n_val, "test": n_test}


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
    box: Any,
    K: Any,
    cfg: DatasetConfig,
    split: str,
    rng: np.random.Generator,
    stored_hw: tuple[int, int],
    scale: float,
) -> tuple[np.ndarray, Any, Any, str]:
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
            box = tuple(v * scale for v in box)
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
    lab: Any,
    box: Any,
    t: float | None,
    frame: Any,
    scene: Any,
    K: Any,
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


def make_dataset(
    cfg: DatasetConfig,
    out_dir: str | Path,
    progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, Any]:
    """Render and write a dataset (see the module docstring for the layout).

    Args:
        cfg: :class:`DatasetConfig`.
        out_dir: the dataset folder (created; must be empty or absent).
        progress: called as ``progress(split, done, total)`` after every stored image.

    Returns:
        the summary written to ``dataset.json`` (counts per split and kind, seconds).

    The images are rendered into a temporary sibling folder (``.NAME.partial``, under the
    folder's lock) that becomes ``out_dir`` only when the dataset is complete: an interrupted
    run leaves no half-written dataset behind, and its re-run starts over.

    Raises:
        InputError: ``out_dir`` exists and is not empty, or another run is writing it.
    """
    final = Path(out_dir)
    if final.exists() and (not final.is_dir() or any(final.iterdir())):
        raise InputError(f"{final} exists and is not empty (or not a folder); choose a new --out")
    tmp = final.with_name(f".{final.name}.partial")
    with folder_lock(tmp, what="dataset make"):
        for child in tmp.iterdir():  # an interrupted run's images: start over
            if child.name != LOCK_NAME:
                shutil.rmtree(child) if child.is_dir() else child.unlink()
        _render_dataset(cfg, tmp, progress)
        (tmp / LOCK_NAME).unlink()
        if final.exists():
            final.rmdir()
        os.replace(tmp, final)
    write_data_yaml(final)  # its `path:` is absolute
    summary = json.loads((final / "dataset.json").read_text())
    summary["data_yaml"] = str((final / "data.yaml").resolve())
    (final / "dataset.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _render_dataset(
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

    def render(self, rng: np.random.Generator, rcfg: Any) -> dict[str, Any]:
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
        self, rng: np.random.Generator, scene: Any, obj: str, fam: str, meta_f: IO[str]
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
        frame: Any,
        lab: Label,
        scene: Any,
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


def parse_objects(text: str) -> tuple[str, ...]:
    """``"A,B,C"`` → ``("A", "B", "C")``, or :class:`ConfigError` naming the valid objects."""
    names = tuple(p.strip().upper() for p in text.split(",") if p.strip())
    bad = [n for n in names if n not in OBJECTS]
    if not names or bad:
        raise ConfigError(
            f"--objects must be a comma-separated list of {', '.join(sorted(OBJECTS))}, "
            f"got {text!r}"
        )
    return names
