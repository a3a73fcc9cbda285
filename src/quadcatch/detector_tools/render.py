"""Domain-randomised onboard frames of thrown boxes for the detector's dataset.

One *scene* = one randomised world — the simulator's own scene (:func:`quadcatch.sim.scene
.add_scene` with :meth:`~quadcatch.sim.scene.SceneConfig.randomized`: floor and backdrop textures,
lights, the thrower's person, arm and hand) with, per background family, the floor and walls
re-textured, background clutter, the kneeling Go1 (B's model) with its front legs at random
catching poses, one object A–D with a random colour or a printed label — and one throw in it.
The object's path is ballistic from a release point to an aim point around the catch centre
(CONTRACT "Throws", with the ranges widened for variety), preceded by the hand phase in which the
thrower's hand carries it along the simulator's arc (:class:`quadcatch.sim.thrower.HandArc`), and
tumbling with a random spin. Drag is left out: the dataset needs plausible positions, not the
exact flight.

Each frame is rendered from the onboard camera at the Go1's ``camera_mount`` site (B's model,
kneeling pose, tilted by a random θ about the horizontal, seed paper Sec. III-B2) as RGB, depth
(MuJoCo's z-buffer in metres, the sensor model's input) and segmentation (geom ids), so that labels
are exact and account for occlusion by the hand or the legs. Exposure, white balance, gamma and
sensor noise are applied to the RGB afterwards.

Backgrounds come in *families*: :data:`TRAIN_BACKGROUNDS` for the train/val splits,
:data:`TEST_BACKGROUNDS` (held out) for the test split, as the issue's "backgrounds not seen in
training" asks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Final

import mujoco
import numpy as np

from quadcatch.conventions import (
    COLOR_HFOV_DEG,
    GRAVITY_M_S2,
    HAND_PHASE_S,
    OBJECTS,
)
from quadcatch.geometry import OPTICAL_TO_MUJOCO_CAMERA
from quadcatch.perception.camera import CameraPose, Intrinsics, silhouette_area_px
from quadcatch.robot import go1_constants as c
from quadcatch.robot.go1_model import CAMERA_MOUNT_SITE, FLOOR_GEOM, build_go1_spec
from quadcatch.sim.objects import OBJECT_GEOM, OBJECT_JOINT, ObjectConfig, add_object
from quadcatch.sim.scene import SceneConfig, add_scene
from quadcatch.sim.thrower import (
    ARM_BODY,
    HAND_BODY,
    PERSON_BODY,
    HandArc,
    HandPose,
    ThrowConfig,
    look_quat,
    random_quat,
)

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
_LABEL_FAMILIES: Final[tuple[str, ...]] = ("checker", "stripes", "gradient")
#: share of training scenes (train/val backgrounds only) whose thrower wears the object's colour:
#: the camouflaged-in-the-hand frames that the held-out test split showed to be the hardest
CAMOUFLAGE_FRACTION: Final[float] = 0.15
TEXTURE_PX: Final[int] = 128
CAMERA_NAME: Final[str] = "dataset_cam"


@dataclass(frozen=True)
class RenderConfig:
    """Camera and randomisation ranges of the dataset renderer.

    Attributes:
        width: rendered frame width [px] (the onboard camera's colour resolution, 640×480).
        height: rendered frame height [px].
        hfov_deg: horizontal field of view (D455 colour ≈ 90°).
        tilt_deg_range: camera pitch θ [deg], positive down (paper Sec. III-B2); around the
            onboard camera's default 10° (sim.render.CameraConfig).
        release_distance_m_range: release point's x in C [m] (CONTRACT: 2.0; widened).
        release_lateral_m: release point's |y| in C ≤ this [m].
        release_height_m_range: release height above the ground [m] (CONTRACT 1.0–1.2; widened).
        aim_center_C_m: the centre of the aim points in C [m] (≈ the catch centre).
        aim_spread_m: aim points uniform within ± this per axis [m].
        flight_time_s_range: flight time to the aim point [s] (CONTRACT 0.45 ± 0.05; widened).
        spin_rev_s_sigma: spin σ [rev/s] about a random axis (CONTRACT: 2).
        shadowsize: MuJoCo shadow map size (1024: ≈ 9 ms per frame instead of ≈ 44 ms).
    """

    width: int = 640
    height: int = 480
    hfov_deg: float = COLOR_HFOV_DEG
    tilt_deg_range: tuple[float, float] = (-2.0, 22.0)
    release_distance_m_range: tuple[float, float] = (1.4, 3.0)
    release_lateral_m: float = 0.4
    release_height_m_range: tuple[float, float] = (0.9, 1.35)
    aim_center_C_m: tuple[float, float, float] = (0.25, 0.0, -0.05)
    aim_spread_m: tuple[float, float, float] = (0.12, 0.2, 0.15)
    flight_time_s_range: tuple[float, float] = (0.38, 0.55)
    spin_rev_s_sigma: float = 2.0
    shadowsize: int = 1024

    def intrinsics(self) -> Intrinsics:
        """The rendered frame's intrinsics (square pixels, centred principal point)."""
        return Intrinsics.from_hfov(self.width, self.height, self.hfov_deg)


@dataclass
class RenderedFrame:
    """One rendered onboard frame with its truth.

    Attributes:
        rgb: (H, W, 3) uint8 after exposure/noise post-processing.
        depth_m: (H, W) float32 true z-depth [m] (0 where nothing within 50 m).
        mask: (H, W) bool, the object's visible pixels.
        hull_area_px: area of the object's unoccluded, unclipped silhouette [px²] (convex hull of
            its projected corners); 0 when the object is behind the camera or parked.
        intrinsics: of ``rgb``.
        T_C_cam: 4×4 camera pose in C.
        p_C_m: object centre in C [m].
        object_name: ``"A"``–``"D"``.
        t_s: time since release [s] (negative in the hand phase).
        background: the background family.
        in_hand: the frame is in the hand phase.
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    mask: np.ndarray
    hull_area_px: float
    intrinsics: Intrinsics
    T_C_cam: np.ndarray
    p_C_m: np.ndarray
    object_name: str
    t_s: float
    background: str
    in_hand: bool
    extra: dict[str, float] = field(default_factory=dict)


# --- procedural textures ---------------------------------------------------------------------
def _colour(rng: np.random.Generator) -> np.ndarray:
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


def procedural_texture(family: str, rng: np.random.Generator, px: int = TEXTURE_PX) -> np.ndarray:
    """A ``(px, px, 3)`` uint8 texture of the given family, with random colours and scales."""
    yy, xx = np.mgrid[0:px, 0:px].astype(np.float64) / px
    c1, c2, c3 = _colour(rng), _colour(rng), _colour(rng)
    if family == "flat":
        img = np.broadcast_to(c1, (px, px, 3)) + rng.normal(0, 0.02, (px, px, 1))
    elif family == "checker":
        n_cells = int(rng.integers(2, 10))
        k = ((np.floor(xx * n_cells) + np.floor(yy * n_cells)) % 2)[..., None]
        img = k * c1 + (1 - k) * c2
    elif family == "gradient":
        a = rng.uniform(0, 2 * np.pi)
        s = (np.cos(a) * xx + np.sin(a) * yy)[..., None]
        s = (s - s.min()) / max(np.ptp(s), 1e-9)
        img = s * c1 + (1 - s) * c2
    elif family == "stripes":
        a = rng.uniform(0, np.pi)
        freq = rng.uniform(2, 12)
        k = (np.sin(2 * np.pi * freq * (np.cos(a) * xx + np.sin(a) * yy)) > 0)[..., None]
        img = k * c1 + (1 - k) * c2
    elif family == "blobs":
        img = np.broadcast_to(c1, (px, px, 3)).copy()
        for _ in range(int(rng.integers(3, 9))):
            cx, cy, r = rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0.05, 0.3)
            w = np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * r**2))[..., None]
            img = img * (1 - w) + w * _colour(rng)
    elif family == "clouds":  # fractal value noise: 3 octaves of bilinearly upsampled grids
        k = _value_noise(rng, xx, yy)[..., None]
        img = k * c1 + (1 - k) * c2
    elif family == "cells":  # Voronoi cells, each a mix of the two colours
        seeds = rng.uniform(0, 1, (int(rng.integers(6, 40)), 2))
        d2 = (xx[..., None] - seeds[:, 0]) ** 2 + (yy[..., None] - seeds[:, 1]) ** 2
        w = rng.uniform(0, 1, len(seeds))[np.argmin(d2, axis=-1)][..., None]
        img = w * c1 + (1 - w) * c2
    elif family == "dots":  # hard-edged dots on a jittered lattice
        n = int(rng.integers(3, 12))
        r = rng.uniform(0.15, 0.45) / n
        cx = (np.floor(xx * n) + 0.5) / n
        cy = (np.floor(yy * n) + 0.5) / n
        k = (np.hypot(xx - cx, yy - cy) < r)[..., None]
        img = k * c1 + (1 - k) * c2
    elif family == "rectangles":  # overlapping axis-aligned rectangles
        img = np.broadcast_to(c1, (px, px, 3)).copy()
        for _ in range(int(rng.integers(4, 16))):
            x0, y0 = rng.uniform(0, 1, 2)
            w_, h_ = rng.uniform(0.05, 0.5, 2)
            m = ((xx >= x0) & (xx < x0 + w_) & (yy >= y0) & (yy < y0 + h_))[..., None]
            img = np.where(m, _colour(rng), img)
    elif family == "lines":  # random straight strokes
        img = np.broadcast_to(c1, (px, px, 3)).copy()
        for _ in range(int(rng.integers(5, 25))):
            p0, p1 = rng.uniform(0, 1, 2), rng.uniform(0, 1, 2)
            d = p1 - p0
            t = np.clip(((xx - p0[0]) * d[0] + (yy - p0[1]) * d[1]) / max(d @ d, 1e-9), 0, 1)
            dist = np.hypot(xx - p0[0] - t * d[0], yy - p0[1] - t * d[1])
            img = np.where((dist < rng.uniform(0.005, 0.03))[..., None], _colour(rng), img)
    elif family == "waves":  # wavy bands, continuous shading
        f1, f2, amp = rng.uniform(1, 6), rng.uniform(1, 6), rng.uniform(0.05, 0.3)
        k = (0.5 + 0.5 * np.sin(2 * np.pi * (f1 * xx + amp * np.sin(2 * np.pi * f2 * yy))))[
            ..., None
        ]
        img = k * c1 + (1 - k) * c2
    elif family == "grid":  # thin lines along both axes, each with its own period and colour
        fx, fy = int(rng.integers(2, 12)), int(rng.integers(2, 12))
        wx, wy = rng.uniform(0.05, 0.3, 2)
        img = np.broadcast_to(c1, (px, px, 3)).copy()
        img = np.where((((xx * fx) % 1) < wx)[..., None], c2, img)
        img = np.where((((yy * fy) % 1) < wy)[..., None], c3, img)
    elif family == "sectors":  # angular wedges about a random centre
        n = int(rng.integers(3, 13))
        cx, cy = rng.uniform(0, 1, 2)
        ang = np.arctan2(yy - cy, xx - cx) + rng.uniform(0, 2 * np.pi)
        k = (np.floor(ang / (2 * np.pi) * 2 * n) % 2)[..., None]
        img = k * c1 + (1 - k) * c2
    elif family == "zigzag":  # bands folded by a triangle wave
        f, period, amp = rng.uniform(2, 10), rng.uniform(2, 10), rng.uniform(0.05, 0.25)
        tri = np.abs((xx * f) % 1 - 0.5)
        k = (((yy + amp * tri) * period) % 1 < 0.5)[..., None]
        img = k * c1 + (1 - k) * c2
    elif family == "hexagons":  # a hexagonal tiling with grout, each tile its own shade
        n = int(rng.integers(3, 10))
        sx, sy = np.meshgrid(np.arange(-1, n + 2), np.arange(-1, n + 2))
        seeds = np.stack([(sx + 0.5 * (sy % 2)) / n, sy * (np.sqrt(3) / 2) / n], -1).reshape(-1, 2)
        d = np.sqrt((xx[..., None] - seeds[:, 0]) ** 2 + (yy[..., None] - seeds[:, 1]) ** 2)
        two = np.partition(d, 1, axis=-1)[..., :2]
        grout = (two[..., 1] - two[..., 0]) < rng.uniform(0.02, 0.1) / n
        shade = rng.uniform(0.6, 1.0, len(seeds))[np.argmin(d, axis=-1)][..., None]
        img = np.where(grout[..., None], c2, shade * c1)
    elif family == "mixture":  # two training families composited through a noise mask
        fam_a, fam_b = (str(f) for f in rng.choice(_MIX_FAMILIES, 2, replace=False))
        tex_a = procedural_texture(fam_a, rng, px).astype(np.float64) / 255.0
        tex_b = procedural_texture(fam_b, rng, px).astype(np.float64) / 255.0
        mask = (_value_noise(rng, xx, yy) > rng.uniform(0.3, 0.7))[..., None]
        img = np.where(mask, tex_a, tex_b)
    elif family == "rings":  # held out
        freq = rng.uniform(3, 12)
        cx, cy = rng.uniform(0, 1, 2)
        k = (np.sin(2 * np.pi * freq * np.hypot(xx - cx, yy - cy)) > 0)[..., None]
        img = k * c1 + (1 - k) * c2
    elif family == "plaid":  # held out
        freq = rng.uniform(2, 8)
        kx = (np.sin(2 * np.pi * freq * xx) > 0.3)[..., None]
        ky = (np.sin(2 * np.pi * freq * yy) > 0.3)[..., None]
        img = c1 * 0.5 + kx * c2 * 0.5 + ky * c3 * 0.5
    elif family == "bricks":  # held out
        rows = int(rng.integers(4, 12))
        cols = rows // 2 + 1
        r = np.floor(yy * rows)
        shift = (r % 2) * 0.5 / cols
        fx = (xx + shift) * cols
        mortar = (((yy * rows) % 1) < 0.1) | ((fx % 1) < 0.06)
        img = np.where(mortar[..., None], c2 * 0.3 + 0.6, c1 * rng.uniform(0.8, 1.0, (px, px, 1)))
    else:
        raise ValueError(f"unknown background family {family!r}")
    return np.clip(np.asarray(img) * 255.0, 0, 255).astype(np.uint8)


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


def _add_textured_material(
    spec: mujoco.MjSpec, name: str, img: np.ndarray, repeat: tuple[float, float]
) -> str:
    tex = spec.add_texture(
        name=f"{name}_tex",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        width=img.shape[1],
        height=img.shape[0],
        nchannel=3,
    )
    tex.data = np.ascontiguousarray(img).tobytes()
    mat = spec.add_material(name=f"{name}_mat")
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"{name}_tex"
    mat.texrepeat = list(repeat)
    return f"{name}_mat"


# --- geometry helpers ------------------------------------------------------------------------
def _quat_from_axis_angle(axis: np.ndarray, ang: float) -> np.ndarray:
    axis = axis / max(np.linalg.norm(axis), 1e-12)
    return np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * axis])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


# --- the scene -------------------------------------------------------------------------------
class ThrowScene:
    """One randomised world and throw; :meth:`frames` renders it at chosen times.

    Args:
        cfg: :class:`RenderConfig`.
        rng: the scene's generator (every draw comes from it).
        object_name: ``"A"``–``"D"``.
        background: a family of :data:`TRAIN_BACKGROUNDS` or :data:`TEST_BACKGROUNDS`.
        object_camouflage: probability that a re-textured training scene prints the object
            with a patch of its own wall or floor texture (see :func:`camouflage_patch`), so
            that the network must find the box by its edges and shading rather than by its
            contrast with the background; 0 (the default) draws nothing, and the scene is the
            one earlier releases rendered from the same generator.
    """

    def __init__(
        self,
        cfg: RenderConfig,
        rng: np.random.Generator,
        object_name: str,
        background: str,
        object_camouflage: float = 0.0,
    ):
        if not 0.0 <= object_camouflage <= 1.0:
            raise ValueError(f"object_camouflage must be in [0, 1], got {object_camouflage}")
        self.cfg = cfg
        self.rng = rng
        self.object_name = object_name
        self.background = background
        self.object_camouflage = object_camouflage
        self.object_camouflaged = False
        self.obj = OBJECTS[object_name]
        self.K = cfg.intrinsics()
        self._draw_throw()
        self.spec = self._build_spec()
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self._pose_robot()
        self._place_camera()
        self.gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, OBJECT_GEOM)
        self.renderer = mujoco.Renderer(self.model, cfg.height, cfg.width)

    # -- randomisation ------------------------------------------------------------------------
    def _draw_throw(self) -> None:
        cfg, rng = self.cfg, self.rng
        self.tilt_rad = math.radians(rng.uniform(*cfg.tilt_deg_range))
        self.flight_s = float(rng.uniform(*cfg.flight_time_s_range))
        # C's origin (front hips) sits ≈ 0.588 m above the ground in the kneeling pose; the exact
        # value comes from the compiled model in _pose_robot, the release height is drawn here
        self.release_height_m = float(rng.uniform(*cfg.release_height_m_range))
        self.release_xy = np.array(
            [rng.uniform(*cfg.release_distance_m_range), rng.uniform(-1, 1) * cfg.release_lateral_m]
        )
        self.aim_C = np.asarray(cfg.aim_center_C_m) + rng.uniform(-1, 1, 3) * np.asarray(
            cfg.aim_spread_m
        )
        self.spin_axis = rng.normal(size=3)
        self.spin_rad_s = 2 * np.pi * abs(rng.normal(0, cfg.spin_rev_s_sigma))
        self.q0 = random_quat(rng)
        self.hand_phase_s = HAND_PHASE_S

    def _build_spec(self) -> mujoco.MjSpec:
        rng, fam = self.rng, self.background
        spec = build_go1_spec()
        # the object first, so that the scene's randomised object colour recolours it
        add_object(spec, ObjectConfig(name=self.object_name, drag=False))
        scene = SceneConfig(shadowsize=self.cfg.shadowsize).randomized(
            rng, object_colour=rng.random() < 0.8
        )
        # training scenes only (the held-out test scenes keep their draws): sometimes the
        # thrower's shirt takes the object's colour, so that the network learns the box's edges
        # rather than its contrast against the hand and arm
        if fam not in TEST_BACKGROUNDS and rng.random() < CAMOUFLAGE_FRACTION:
            obj_rgb = (
                np.asarray(scene.object_rgba[:3])
                if scene.object_rgba is not None
                else np.asarray(OBJECTS[self.object_name].rgba[:3])
            )
            r, g, b = np.clip(obj_rgb + rng.normal(0, 0.05, 3), 0, 1)
            scene = dataclasses.replace(scene, shirt_rgb=(float(r), float(g), float(b)))
        self.scene_cfg = scene
        add_scene(spec, scene)
        spec.visual.map.znear = 0.01
        # the scene draws from its own texture kinds; any other family replaces floor and walls
        surfaces: list[np.ndarray] = []  # the floor's and walls' textures, for camouflage
        if fam != SCENE_BACKGROUND:
            surfaces.append(procedural_texture(fam, rng))
            floor_mat = _add_textured_material(
                spec, "dr_floor", surfaces[-1], (rng.uniform(1, 8),) * 2
            )
            spec.geom(FLOOR_GEOM).material = floor_mat
            surfaces.append(procedural_texture(fam, rng))
            wall_mat = _add_textured_material(
                spec, "dr_wall", surfaces[-1], (rng.uniform(1, 3),) * 2
            )
            for name in ("backdrop_back", "backdrop_left", "backdrop_right", "backdrop_rear"):
                g = spec.geom(name)
                if g is not None:
                    g.material = wall_mat
        # clutter: non-box primitives between the thrower and the backdrop
        wb = spec.worldbody
        for i in range(int(rng.integers(0, 6))):
            kind = rng.choice(
                [
                    mujoco.mjtGeom.mjGEOM_SPHERE,
                    mujoco.mjtGeom.mjGEOM_CYLINDER,
                    mujoco.mjtGeom.mjGEOM_CAPSULE,
                ]
            )
            wb.add_geom(
                name=f"clutter{i}",
                type=kind,
                size=[rng.uniform(0.05, 0.3), rng.uniform(0.1, 0.6), 0],
                pos=[
                    rng.uniform(2.8, scene.backdrop_distance_m - 0.2),
                    rng.uniform(-2.5, 2.5),
                    rng.uniform(0, 1.5),
                ],
                rgba=[*_colour(rng), 1.0],
                contype=0,
                conaffinity=0,
            )
        # the object: sometimes a printed label, a random finish
        geom = spec.geom(OBJECT_GEOM)
        # (the draw only when asked for: the default scenes stay those of earlier releases)
        self.object_camouflaged = bool(
            self.object_camouflage > 0.0
            and surfaces
            and fam not in TEST_BACKGROUNDS
            and rng.random() < self.object_camouflage
        )
        if self.object_camouflaged:
            src = surfaces[int(rng.integers(len(surfaces)))]
            geom.material = _add_textured_material(
                spec, "camouflage", camouflage_patch(src, rng), (1, 1)
            )
            geom.rgba = [1, 1, 1, 1]
        elif rng.random() < 0.3:
            geom.material = _add_textured_material(
                spec, "label", procedural_texture(str(rng.choice(_LABEL_FAMILIES)), rng, 32), (1, 1)
            )
            geom.rgba = [1, 1, 1, 1]
        else:
            mat = spec.add_material(name="object_finish")
            mat.specular = float(rng.uniform(0.0, 0.6))
            mat.shininess = float(rng.uniform(0.0, 0.8))
            geom.material = "object_finish"
        spec.worldbody.add_camera(name=CAMERA_NAME, pos=[0, 0, 1], fovy=45.0)
        return spec

    def _pose_robot(self) -> None:
        m, d, rng = self.model, self.data, self.rng
        d.qpos[:3] = c.KNEEL_TRUNK_POS_M
        d.qpos[3:7] = c.KNEEL_TRUNK_QUAT
        q = c.kneel_q()
        # front legs at random catching poses (abduction open/closed, thigh and knee ± 0.35 rad)
        for leg in ("FR", "FL"):
            for kind, spread in (("hip", 0.3), ("thigh", 0.35), ("calf", 0.35)):
                i = c.joint_index(leg, kind)
                q[i] += rng.uniform(-spread, spread)
        d.qpos[7:19] = q
        mujoco.mj_forward(m, d)
        hips = [d.joint(c.joint_name(leg, "hip")).id for leg in ("FR", "FL")]
        anchors = np.array([d.xanchor[j] for j in hips])
        self.origin_C_world = anchors.mean(axis=0)  # C: world-aligned axes at the front hips
        release_C = np.array(
            [*self.release_xy, self.release_height_m - self.origin_C_world[2]], dtype=float
        )
        self.release_C = release_C
        T = self.flight_s
        g = np.array([0.0, 0.0, -GRAVITY_M_S2])
        self.v0_C = (self.aim_C - release_C - 0.5 * g * T**2) / T
        self.throw_cfg = ThrowConfig(object=self.object_name, hand_phase_s=self.hand_phase_s)
        plan = SimpleNamespace(
            release_vel_C=self.v0_C,
            release_pos_C=release_C,
            hand_start_t_s=-self.hand_phase_s,
            release_t_s=0.0,
        )
        self.arc = HandArc(plan, self.throw_cfg)  # type: ignore[arg-type]

    def _to_world(self, p_C: np.ndarray) -> np.ndarray:
        return np.asarray(p_C) + self.origin_C_world

    def _set_mocap(self, body: str, pos: np.ndarray, quat: np.ndarray) -> None:
        mid = self.model.body(body).mocapid[0]
        self.data.mocap_pos[mid] = pos
        self.data.mocap_quat[mid] = quat

    def _place_camera(self) -> None:
        m, d = self.model, self.data
        mount_world = d.site(CAMERA_MOUNT_SITE).xpos.copy()
        pose = CameraPose.from_tilt(self.tilt_rad, mount_world - self.origin_C_world)
        self.pose = pose
        # MuJoCo cameras look along their −z with y up: R_mj = R_optical · diag(1, −1, −1)
        R_world_mj = pose.R_C_cam @ OPTICAL_TO_MUJOCO_CAMERA
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R_world_mj.reshape(-1))
        cam = m.camera(CAMERA_NAME)
        cam.pos[:] = mount_world
        cam.quat[:] = quat
        m.cam_fovy[cam.id] = math.degrees(2 * math.atan((self.cfg.height / 2) / self.K.fy))

    # -- the throw ----------------------------------------------------------------------------
    def object_pose_C(self, t_s: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """Object centre in C, orientation quaternion and whether it is in the hand at ``t_s``
        (seconds since release; the hand phase, C's :class:`HandArc`, is ``[-T_h, 0)``)."""
        if t_s < 0:
            return self.arc.pose(t_s).p_C, self.q0, True
        g = np.array([0.0, 0.0, -GRAVITY_M_S2])
        p = self.release_C + self.v0_C * t_s + 0.5 * g * t_s**2
        q = _quat_mul(_quat_from_axis_angle(self.spin_axis, self.spin_rad_s * t_s), self.q0)
        return p, q, False

    def _pose_thrower(self, hp: HandPose) -> None:
        """Place C's thrower bodies as :class:`quadcatch.sim.thrower.Thrower` does."""
        p_hand = self._to_world(hp.p_C)
        shoulder = self._to_world(hp.shoulder_C)
        arm_dir = p_hand - shoulder
        self._set_mocap(HAND_BODY, p_hand, look_quat(-hp.tangent_C, arm_dir))
        self._set_mocap(ARM_BODY, shoulder, look_quat(arm_dir, hp.tangent_C))
        start = self.arc.pose(self.arc.t_start)
        self._set_mocap(
            PERSON_BODY,
            self._to_world(start.shoulder_C),
            look_quat(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])),
        )

    def render(self, t_s: float | None, arm_t_s: float | None = None) -> RenderedFrame:
        """Render the frame at ``t_s`` after release; ``None`` → the object parked out of view
        (an empty frame with the thrower's arm at rest, or, given ``arm_t_s``, posed as at that
        time of the throw: an empty hand in motion, the detector's likeliest false positive)."""
        m, d = self.model, self.data
        jadr = m.joint(OBJECT_JOINT).qposadr[0]
        if t_s is None:
            p_C, q, in_hand = np.array([0.0, 8.0, 1.0]) - self.origin_C_world, self.q0, False
            arm_t = self.arc.t_start if arm_t_s is None else arm_t_s
            self._pose_thrower(self.arc.pose(arm_t))
        else:
            p_C, q, in_hand = self.object_pose_C(t_s)
            self._pose_thrower(self.arc.pose(t_s))
        d.qpos[jadr : jadr + 3] = self._to_world(p_C)
        d.qpos[jadr + 3 : jadr + 7] = q
        mujoco.mj_forward(m, d)
        r = self.renderer
        r.update_scene(d, camera=CAMERA_NAME)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(d, camera=CAMERA_NAME)
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        r.update_scene(d, camera=CAMERA_NAME)
        seg = r.render()
        r.disable_segmentation_rendering()
        mask = (seg[..., 0] == self.gid) & (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM))
        depth[depth > 49.0] = 0.0
        R_C_obj = np.zeros(9)
        mujoco.mju_quat2Mat(R_C_obj, q)
        p_cam = self.pose.to_cam(p_C)
        hull = (
            silhouette_area_px(
                self.obj.size_m, p_cam, self.pose.R_C_cam.T @ R_C_obj.reshape(3, 3), self.K
            )
            if t_s is not None
            else 0.0
        )
        return RenderedFrame(
            rgb=rgb,
            depth_m=depth,
            mask=mask,
            hull_area_px=hull,
            intrinsics=self.K,
            T_C_cam=self.pose.T,
            p_C_m=p_C,
            object_name=self.object_name,
            t_s=float("nan") if t_s is None else float(t_s),
            background=self.background,
            in_hand=in_hand,
            extra={"tilt_deg": math.degrees(self.tilt_rad)},
        )

    def frames(self, times_s: list[float | None]) -> Iterator[RenderedFrame]:
        for t in times_s:
            yield self.render(t)

    def close(self) -> None:
        self.renderer.close()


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
