"""What the detector's frames look like: the background families (:data:`TRAIN_BACKGROUNDS`, the
held-out :data:`TEST_BACKGROUNDS`), their procedural textures, camouflage patches, and the
camera's image post-processing (exposure, white balance, gamma, blur, sensor noise). Pure numpy
on a seeded generator: the same draws give the same pixels."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Final

import numpy as np

#: train/val backgrounds: the scene's own randomised draw (sim.scene's texture kinds: noise,
#: stripes, tiles, checker, flat) or one of this module's families; the test split's families are
#: held out (never in training)
SCENE_BACKGROUND: Final[str] = "scene"  # the scene's own randomised draw (SceneConfig.randomized)


TRAIN_BACKGROUNDS: Final[tuple[str, ...]] = (
    SCENE_BACKGROUND,
    "gradient",
    "stripes",
    "checker",
    "clouds",
    "cells",
    "dots",
    "rectangles",
    "lines",
    "waves",
)


TEST_BACKGROUNDS: Final[tuple[str, ...]] = ("rings", "plaid", "blobs", "bricks")


#: further training families, off by default so that the default draw (and with it every
#: recorded ``dataset make`` command) stays as it was; ``--backgrounds`` turns them on. Tilings,
#: polar and folded patterns, and ``mixture``: two of the training families composited through a
#: random noise mask, with floor and walls each drawing their own pair.
EXTRA_TRAIN_BACKGROUNDS: Final[tuple[str, ...]] = (
    "grid",
    "sectors",
    "zigzag",
    "hexagons",
    "mixture",
)


#: every family ``--backgrounds`` may name (never a held-out one)
ALL_TRAIN_BACKGROUNDS: Final[tuple[str, ...]] = (*TRAIN_BACKGROUNDS, *EXTRA_TRAIN_BACKGROUNDS)


#: what a ``mixture`` composites
_MIX_FAMILIES: Final[tuple[str, ...]] = tuple(
    f for f in ALL_TRAIN_BACKGROUNDS if f not in (SCENE_BACKGROUND, "mixture")
)


#: the families a printed label on an object draws from
LABEL_FAMILIES: Final[tuple[str, ...]] = ("checker", "stripes", "gradient")


TEXTURE_PX: Final[int] = 128


# --- procedural textures ---------------------------------------------------------------------
def random_colour(rng: np.random.Generator) -> np.ndarray:
    """A random RGB colour in [0, 1]³."""
    return rng.uniform(0.0, 1.0, 3)


def _value_noise(rng: np.random.Generator, xx: np.ndarray, yy: np.ndarray) -> np.ndarray:
    """Fractal value noise in [0, 1]: 3 octaves of bilinearly upsampled random grids."""
    acc = np.zeros(xx.shape)
    for octave in range(3):
        n = 2 ** (octave + int(rng.integers(1, 3)))
        grid = rng.uniform(0, 1, (n + 1, n + 1))
        gx, gy = xx * n, yy * n
        i, j = np.floor(gx).astype(int), np.floor(gy).astype(int)
        fx, fy = gx - i, gy - j
        v = (
            grid[j, i] * (1 - fx) * (1 - fy)
            + grid[j, i + 1] * fx * (1 - fy)
            + grid[j + 1, i] * (1 - fx) * fy
            + grid[j + 1, i + 1] * fx * fy
        )
        acc += v / 2**octave
    return np.asarray((acc - acc.min()) / max(np.ptp(acc), 1e-9))


class _Canvas:
    """A texture's pixel grid in [0, 1)² (``xx``, ``yy``, ``px`` a side) and its three random
    colours, drawn in that order for every family."""

    def __init__(self, rng: np.random.Generator, px: int) -> None:
        self.px = px
        self.yy, self.xx = np.mgrid[0:px, 0:px].astype(np.float64) / px
        self.c1, self.c2, self.c3 = random_colour(rng), random_colour(rng), random_colour(rng)


_Recipe = Callable[[_Canvas, np.random.Generator], np.ndarray]
#: background family → the recipe painting it (an RGB float image in [0, 1])
_RECIPES: dict[str, _Recipe] = {}


def _recipe(family: str) -> Callable[[_Recipe], _Recipe]:
    def register(f: _Recipe) -> _Recipe:
        _RECIPES[family] = f
        return f

    return register


@_recipe("flat")
def _flat(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """One colour with a little noise."""
    px, c1 = cv.px, cv.c1
    img = np.broadcast_to(c1, (px, px, 3)) + rng.normal(0, 0.02, (px, px, 1))
    return np.asarray(img)


@_recipe("checker")
def _checker(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """A checkerboard of 2–9 cells a side."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    n_cells = int(rng.integers(2, 10))
    k = ((np.floor(xx * n_cells) + np.floor(yy * n_cells)) % 2)[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("gradient")
def _gradient(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """A linear blend of two colours in a random direction."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    a = rng.uniform(0, 2 * np.pi)
    s = (np.cos(a) * xx + np.sin(a) * yy)[..., None]
    s = (s - s.min()) / max(np.ptp(s), 1e-9)
    img = s * c1 + (1 - s) * c2
    return np.asarray(img)


@_recipe("stripes")
def _stripes(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Hard-edged stripes of a random angle and frequency."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    a = rng.uniform(0, np.pi)
    freq = rng.uniform(2, 12)
    k = (np.sin(2 * np.pi * freq * (np.cos(a) * xx + np.sin(a) * yy)) > 0)[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("blobs")
def _blobs(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Soft Gaussian blobs of random colours on a plain ground (held out)."""
    xx, yy, px, c1 = cv.xx, cv.yy, cv.px, cv.c1
    img = np.broadcast_to(c1, (px, px, 3)).copy()
    for _ in range(int(rng.integers(3, 9))):
        cx, cy, r = rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0.05, 0.3)
        w = np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * r**2))[..., None]
        img = img * (1 - w) + w * random_colour(rng)
    return np.asarray(img)


@_recipe("clouds")
def _clouds(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Fractal value noise: 3 octaves of bilinearly upsampled grids."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    k = _value_noise(rng, xx, yy)[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("cells")
def _cells(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Voronoi cells, each a mix of the two colours."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    seeds = rng.uniform(0, 1, (int(rng.integers(6, 40)), 2))
    d2 = (xx[..., None] - seeds[:, 0]) ** 2 + (yy[..., None] - seeds[:, 1]) ** 2
    w = rng.uniform(0, 1, len(seeds))[np.argmin(d2, axis=-1)][..., None]
    img = w * c1 + (1 - w) * c2
    return np.asarray(img)


@_recipe("dots")
def _dots(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Hard-edged dots on a jittered lattice."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    n = int(rng.integers(3, 12))
    r = rng.uniform(0.15, 0.45) / n
    cx = (np.floor(xx * n) + 0.5) / n
    cy = (np.floor(yy * n) + 0.5) / n
    k = (np.hypot(xx - cx, yy - cy) < r)[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("rectangles")
def _rectangles(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Overlapping axis-aligned rectangles."""
    xx, yy, px, c1 = cv.xx, cv.yy, cv.px, cv.c1
    img = np.broadcast_to(c1, (px, px, 3)).copy()
    for _ in range(int(rng.integers(4, 16))):
        x0, y0 = rng.uniform(0, 1, 2)
        w_, h_ = rng.uniform(0.05, 0.5, 2)
        m = ((xx >= x0) & (xx < x0 + w_) & (yy >= y0) & (yy < y0 + h_))[..., None]
        img = np.where(m, random_colour(rng), img)
    return np.asarray(img)


@_recipe("lines")
def _lines(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Random straight strokes."""
    xx, yy, px, c1 = cv.xx, cv.yy, cv.px, cv.c1
    img = np.broadcast_to(c1, (px, px, 3)).copy()
    for _ in range(int(rng.integers(5, 25))):
        p0, p1 = rng.uniform(0, 1, 2), rng.uniform(0, 1, 2)
        d = p1 - p0
        t = np.clip(((xx - p0[0]) * d[0] + (yy - p0[1]) * d[1]) / max(d @ d, 1e-9), 0, 1)
        dist = np.hypot(xx - p0[0] - t * d[0], yy - p0[1] - t * d[1])
        img = np.where((dist < rng.uniform(0.005, 0.03))[..., None], random_colour(rng), img)
    return np.asarray(img)


@_recipe("waves")
def _waves(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Wavy bands, continuous shading."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    f1, f2, amp = rng.uniform(1, 6), rng.uniform(1, 6), rng.uniform(0.05, 0.3)
    k = (0.5 + 0.5 * np.sin(2 * np.pi * (f1 * xx + amp * np.sin(2 * np.pi * f2 * yy))))[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("grid")
def _grid(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Thin lines along both axes, each with its own period and colour."""
    xx, yy, px, c1, c2, c3 = cv.xx, cv.yy, cv.px, cv.c1, cv.c2, cv.c3
    fx, fy = int(rng.integers(2, 12)), int(rng.integers(2, 12))
    wx, wy = rng.uniform(0.05, 0.3, 2)
    img = np.broadcast_to(c1, (px, px, 3)).copy()
    img = np.where((((xx * fx) % 1) < wx)[..., None], c2, img)
    img = np.where((((yy * fy) % 1) < wy)[..., None], c3, img)
    return np.asarray(img)


@_recipe("sectors")
def _sectors(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Angular wedges about a random centre."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    n = int(rng.integers(3, 13))
    cx, cy = rng.uniform(0, 1, 2)
    ang = np.arctan2(yy - cy, xx - cx) + rng.uniform(0, 2 * np.pi)
    k = (np.floor(ang / (2 * np.pi) * 2 * n) % 2)[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("zigzag")
def _zigzag(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Bands folded by a triangle wave."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    f, period, amp = rng.uniform(2, 10), rng.uniform(2, 10), rng.uniform(0.05, 0.25)
    tri = np.abs((xx * f) % 1 - 0.5)
    k = (((yy + amp * tri) * period) % 1 < 0.5)[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("hexagons")
def _hexagons(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """A hexagonal tiling with grout, each tile its own shade."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    n = int(rng.integers(3, 10))
    sx, sy = np.meshgrid(np.arange(-1, n + 2), np.arange(-1, n + 2))
    seeds = np.stack([(sx + 0.5 * (sy % 2)) / n, sy * (np.sqrt(3) / 2) / n], -1).reshape(-1, 2)
    d = np.sqrt((xx[..., None] - seeds[:, 0]) ** 2 + (yy[..., None] - seeds[:, 1]) ** 2)
    two = np.partition(d, 1, axis=-1)[..., :2]
    grout = (two[..., 1] - two[..., 0]) < rng.uniform(0.02, 0.1) / n
    shade = rng.uniform(0.6, 1.0, len(seeds))[np.argmin(d, axis=-1)][..., None]
    img = np.where(grout[..., None], c2, shade * c1)
    return np.asarray(img)


@_recipe("mixture")
def _mixture(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Two training families composited through a noise mask."""
    xx, yy = cv.xx, cv.yy
    fam_a, fam_b = (str(f) for f in rng.choice(_MIX_FAMILIES, 2, replace=False))
    tex_a = procedural_texture(fam_a, rng, cv.px).astype(np.float64) / 255.0
    tex_b = procedural_texture(fam_b, rng, cv.px).astype(np.float64) / 255.0
    mask = (_value_noise(rng, xx, yy) > rng.uniform(0.3, 0.7))[..., None]
    img = np.where(mask, tex_a, tex_b)
    return np.asarray(img)


@_recipe("rings")
def _rings(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Concentric rings about a random centre (held out)."""
    xx, yy, c1, c2 = cv.xx, cv.yy, cv.c1, cv.c2
    freq = rng.uniform(3, 12)
    cx, cy = rng.uniform(0, 1, 2)
    k = (np.sin(2 * np.pi * freq * np.hypot(xx - cx, yy - cy)) > 0)[..., None]
    img = k * c1 + (1 - k) * c2
    return np.asarray(img)


@_recipe("plaid")
def _plaid(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Crossed bands of three colours (held out)."""
    xx, yy, c1, c2, c3 = cv.xx, cv.yy, cv.c1, cv.c2, cv.c3
    freq = rng.uniform(2, 8)
    kx = (np.sin(2 * np.pi * freq * xx) > 0.3)[..., None]
    ky = (np.sin(2 * np.pi * freq * yy) > 0.3)[..., None]
    img = c1 * 0.5 + kx * c2 * 0.5 + ky * c3 * 0.5
    return np.asarray(img)


@_recipe("bricks")
def _bricks(cv: _Canvas, rng: np.random.Generator) -> np.ndarray:
    """Staggered bricks with mortar joints (held out)."""
    xx, yy, px, c1, c2 = cv.xx, cv.yy, cv.px, cv.c1, cv.c2
    rows = int(rng.integers(4, 12))
    cols = rows // 2 + 1
    r = np.floor(yy * rows)
    shift = (r % 2) * 0.5 / cols
    fx = (xx + shift) * cols
    mortar = (((yy * rows) % 1) < 0.1) | ((fx % 1) < 0.06)
    img = np.where(mortar[..., None], c2 * 0.3 + 0.6, c1 * rng.uniform(0.8, 1.0, (px, px, 1)))
    return np.asarray(img)


def procedural_texture(family: str, rng: np.random.Generator, px: int = TEXTURE_PX) -> np.ndarray:
    """A ``(px, px, 3)`` uint8 texture of the given family, with random colours and scales."""
    recipe = _RECIPES.get(family)
    canvas = _Canvas(rng, px)  # (the colours are drawn before the family is checked, as always)
    if recipe is None:
        raise ValueError(f"unknown background family {family!r}")
    return np.clip(recipe(canvas, rng) * 255.0, 0, 255).astype(np.uint8)


def camouflage_patch(
    texture: np.ndarray,
    rng: np.random.Generator,
    px: int = 32,
    share_range: tuple[float, float] = (0.25, 0.6),
) -> np.ndarray:
    """A ``(px, px, 3)`` patch of ``texture`` for printing on the object (camouflage).

    A random square window covering ``share_range`` of the texture's side, resampled to
    ``px`` (nearest neighbour: the pattern's edges stay hard, as on the wall), so that the box
    wears the colours and pattern of the surface behind it.
    """
    h, w = texture.shape[:2]
    side = max(2, round(float(min(h, w) * rng.uniform(*share_range))))
    y0 = int(rng.integers(0, h - side + 1))
    x0 = int(rng.integers(0, w - side + 1))
    idx = (np.arange(px) * side) // px
    return np.ascontiguousarray(texture[y0 + idx][:, x0 + idx])


def post_process(rgb: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Exposure gain, white balance, gamma and sensor noise on a rendered RGB frame."""
    x = rgb.astype(np.float32) / 255.0
    x = x * rng.uniform(0.65, 1.4) * rng.uniform(0.9, 1.1, 3)
    x = np.clip(x, 0.0, 1.0) ** rng.uniform(0.8, 1.25)
    sigma = rng.uniform(0.0, 0.03)
    if sigma > 0:
        x = x + rng.normal(0.0, sigma, x.shape).astype(np.float32)
    return np.clip(x * 255.0 + 0.5, 0, 255).astype(np.uint8)


def gaussian_blur(rgb: np.ndarray, sigma_px: float) -> np.ndarray:
    """Separable Gaussian blur (the paper's blur augmentation, applied offline)."""
    r = max(1, math.ceil(3 * sigma_px))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma_px) ** 2)
    k /= k.sum()
    x = rgb.astype(np.float32)
    pad = np.pad(x, ((r, r), (r, r), (0, 0)), mode="edge")
    tmp = np.asarray(sum(k[i] * pad[:, i : i + x.shape[1]] for i in range(2 * r + 1)))
    out = sum(k[i] * tmp[i : i + x.shape[0]] for i in range(2 * r + 1))
    return np.clip(np.asarray(out) + 0.5, 0, 255).astype(np.uint8)
