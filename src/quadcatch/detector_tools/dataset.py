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

import json
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadcatch.config import require
from quadcatch.conventions import OBJECTS, TEST_OBJECT, TRAINING_OBJECTS
from quadcatch.detector_tools.dataset_writer import render_dataset
from quadcatch.detector_tools.labels import (
    write_data_yaml,
)
from quadcatch.errors import ConfigError, InputError
from quadcatch.fileio import LOCK_NAME, folder_lock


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
        render_dataset(cfg, tmp, progress)
        (tmp / LOCK_NAME).unlink()
        if final.exists():
            final.rmdir()
        os.replace(tmp, final)
    write_data_yaml(final)  # its `path:` is absolute
    summary = json.loads((final / "dataset.json").read_text())
    summary["data_yaml"] = str((final / "data.yaml").resolve())
    (final / "dataset.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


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
