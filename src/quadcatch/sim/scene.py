"""The scene around the robot: floor and backdrop textures, lights, the thrower's body, views.

:func:`add_scene` is an *extra* for :class:`quadcatch.sim.world.World` (a callable on the
:class:`mujoco.MjSpec`). It adds

* procedural textures (numpy-generated, seeded: value noise, stripes, tiles, checker, flat with
  grain) on the floor (the robot model's ``floor`` plane when present) and on a backdrop (a back
  wall behind the thrower and two side walls, visual only);
* a shadow-casting key light plus fill lights, and the headlight's ambient/diffuse levels;
* the thrower: a person (torso, head, legs — one mocap body), the throwing arm (a capsule from
  the shoulder, mocap) and the hand (palm and thumb, mocap), all visual only (no collisions) so
  that they occlude the object in the images but never touch it; :class:`quadcatch.sim.thrower
  .Thrower` moves them;
* two fixed external cameras for videos (``external_side``, ``external_front``);
* render quality settings (shadow map size, MSAA samples, off-screen buffer size).

:meth:`SceneConfig.randomized` draws a new scene for the detector's dataset: textures (kind,
colours, scale), the backdrop distance, lights (direction, intensity, colour temperature),
the thrower's clothes and skin, and optionally the object's colour.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Final

import mujoco
import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.sim.objects import OBJECT_GEOM
from quadcatch.sim.thrower import ARM_BODY, ARM_LENGTH_M, HAND_BODY, PERSON_BODY

FLOOR_GEOM: Final[str] = "floor"
TEXTURE_KINDS: Final[tuple[str, ...]] = ("noise", "stripes", "tiles", "checker", "flat")
EXTERNAL_CAMERAS: Final[tuple[str, ...]] = ("external_side", "external_front")
_TEX_PX: Final[int] = 256
_VISUAL_GROUP: Final[int] = 1

RGB = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class TextureConfig:
    """A procedural texture: ``kind`` in :data:`TEXTURE_KINDS`, two colours, scale, seed.

    Attributes:
        kind: pattern.
        rgb1: main colour (RGB in [0, 1]).
        rgb2: second colour.
        repeat: texture repeats per metre.
        contrast: 0 = flat ``rgb1`` … 1 = full ``rgb1``/``rgb2`` pattern.
        grain: per-pixel noise amplitude added on top (0–1).
        seed: seeds the pattern's randomness.
    """

    kind: str = "noise"
    rgb1: RGB = (0.55, 0.55, 0.52)
    rgb2: RGB = (0.40, 0.40, 0.38)
    repeat: float = 0.5
    contrast: float = 1.0
    grain: float = 0.04
    seed: int = 0

    def __post_init__(self) -> None:
        require(
            self.kind in TEXTURE_KINDS,
            f"TextureConfig.kind must be one of {', '.join(TEXTURE_KINDS)}, got {self.kind!r}",
        )
        for name in ("rgb1", "rgb2"):
            c = getattr(self, name)
            require(
                len(c) == 3 and all(0.0 <= float(v) <= 1.0 for v in c),
                f"TextureConfig.{name} must be 3 numbers in [0, 1], got {c!r}",
            )
        require_positive("TextureConfig.repeat", self.repeat)
        require(
            0.0 <= self.contrast <= 1.0,
            f"TextureConfig.contrast must be in [0, 1], got {self.contrast}",
        )
        require(
            0.0 <= self.grain <= 1.0, f"TextureConfig.grain must be in [0, 1], got {self.grain}"
        )

    def image(self, size_px: int = _TEX_PX) -> np.ndarray:
        """The (size, size, 3) uint8 texture image (deterministic in the config)."""
        rng = np.random.default_rng(self.seed)
        n = size_px
        yy, xx = np.mgrid[0:n, 0:n] / n
        if self.kind == "noise":  # 4 octaves of bilinear value noise, tileable
            w = np.zeros((n, n))
            amp, total = 1.0, 0.0
            for octave in range(4):
                g = 4 * 2**octave
                grid = rng.random((g, g))
                gx, gy = xx * g, yy * g
                x0, y0 = np.floor(gx).astype(int), np.floor(gy).astype(int)
                fx, fy = gx - x0, gy - y0
                fx, fy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
                x1, y1 = (x0 + 1) % g, (y0 + 1) % g
                x0, y0 = x0 % g, y0 % g
                top = grid[y0, x0] * (1 - fx) + grid[y0, x1] * fx
                bot = grid[y1, x0] * (1 - fx) + grid[y1, x1] * fx
                w += amp * (top * (1 - fy) + bot * fy)
                total += amp
                amp *= 0.5
            w /= total
            w = np.clip((w - w.mean()) * 2.5 + 0.5, 0, 1)
        elif self.kind == "stripes":
            k = int(rng.integers(3, 12))
            w = 0.5 + 0.5 * np.sign(np.sin(2 * math.pi * k * xx + rng.uniform(0, 2 * math.pi)))
        elif self.kind == "tiles":
            k = int(rng.integers(2, 8))
            shade = rng.random((k, k))
            w = shade[(yy * k).astype(int) % k, (xx * k).astype(int) % k]
            mortar = (((xx * k) % 1.0) < 0.04) | (((yy * k) % 1.0) < 0.04)
            w = np.where(mortar, 1.0, 0.6 * w)
        elif self.kind == "checker":
            k = int(rng.integers(2, 10))
            w = (((xx * k).astype(int) + (yy * k).astype(int)) % 2).astype(float)
        else:  # flat
            w = np.zeros((n, n))
        w = self.contrast * w
        c1, c2 = np.asarray(self.rgb1), np.asarray(self.rgb2)
        img = c1[None, None, :] * (1 - w[..., None]) + c2[None, None, :] * w[..., None]
        if self.grain > 0:
            img = img + self.grain * (rng.random((n, n, 1)) - 0.5)
        return np.asarray(np.clip(img * 255.0 + 0.5, 0, 255), dtype=np.uint8)


@dataclass(frozen=True)
class LightConfig:
    """One light: direction (towards which it shines, world frame), position, colour.

    Attributes:
        pos_m: position [m] (world).
        dir: direction it shines (world, need not be unit).
        diffuse: RGB diffuse intensity.
        directional: directional (sun-like) or spot. The key light is a spot: a directional
            light's shadow map must cover the whole scene and, at 1024 px, shows moiré "shadow
            acne" on the floor; a spot's frustum is tighter and its shadows clean.
        cutoff_deg: spot cone half-angle [deg].
        castshadow: casts shadows (each shadow-casting light costs one shadow pass per frame).
    """

    pos_m: tuple[float, float, float] = (1.5, -1.5, 4.0)
    dir: tuple[float, float, float] = (-0.3, 0.4, -1.0)
    diffuse: RGB = (0.7, 0.7, 0.7)
    directional: bool = False
    cutoff_deg: float = 60.0
    castshadow: bool = True


@dataclass(frozen=True)
class SceneConfig:
    """The look of the world (defaults: a neutral grey-green room, one shadow-casting light).

    Attributes:
        floor: texture of the floor.
        backdrop: texture of the back and side walls.
        backdrop_distance_m: back wall's distance along world x from the robot [m].
        side_wall_distance_m: side walls' distance along ±world y [m].
        wall_height_m: wall height [m].
        lights: the scene's lights (the first one casts the shadow).
        ambient: headlight ambient RGB.
        headlight_diffuse: headlight diffuse RGB.
        skin_rgb, shirt_rgb, trousers_rgb: the thrower's colours.
        object_rgba: override of the object's colour (``None``: the CONTRACT colour).
        shadows: render cast shadows. Off by default: on this machine's Mesa (llvmpipe) the
            shadow pass costs 3–6× an unshadowed frame whatever the map size (128–1024 px
            measured, ``benchmarks/bench_render.py``), which would make onboard rendering
            slower than real time. Without them objects, robot and thrower cast no shadow on
            the floor; diffuse/specular shading from the lights stays.
        shadowsize: shadow-map size [px] when ``shadows`` (MuJoCo's default 4096 is slower still;
            1024 gives slightly softer, blockier shadow edges).
        offsamples: MSAA samples of the off-screen buffer (0 = aliased edges, fastest).
        offwidth, offheight: off-screen buffer size [px] (≥ every rendered image).
    """

    floor: TextureConfig = TextureConfig()
    backdrop: TextureConfig = TextureConfig(
        kind="tiles", rgb1=(0.72, 0.74, 0.70), rgb2=(0.55, 0.58, 0.60), repeat=0.4, seed=1
    )
    backdrop_distance_m: float = 4.5
    side_wall_distance_m: float = 3.0
    wall_height_m: float = 3.0
    lights: tuple[LightConfig, ...] = (
        LightConfig(),
        LightConfig(
            pos_m=(-1.0, 1.0, 2.5), dir=(0.5, -0.3, -1.0), diffuse=(0.3, 0.3, 0.3), castshadow=False
        ),
    )
    ambient: RGB = (0.35, 0.35, 0.35)
    headlight_diffuse: RGB = (0.25, 0.25, 0.25)
    skin_rgb: RGB = (0.87, 0.68, 0.55)
    shirt_rgb: RGB = (0.45, 0.42, 0.36)
    trousers_rgb: RGB = (0.15, 0.15, 0.2)
    object_rgba: RGBA | None = None
    shadows: bool = False
    shadowsize: int = 1024
    offsamples: int = 0
    offwidth: int = 1280
    offheight: int = 720

    def __post_init__(self) -> None:
        require_positive("SceneConfig.backdrop_distance_m", self.backdrop_distance_m)
        require_positive("SceneConfig.side_wall_distance_m", self.side_wall_distance_m)
        require_positive("SceneConfig.wall_height_m", self.wall_height_m)
        require(
            len(self.lights) <= 6, f"SceneConfig.lights: at most 6 lights, got {len(self.lights)}"
        )
        require(
            self.shadowsize >= 64, f"SceneConfig.shadowsize must be ≥ 64, got {self.shadowsize}"
        )
        require_non_negative("SceneConfig.offsamples", self.offsamples)
        require(
            self.offwidth > 0 and self.offheight > 0, "SceneConfig.offwidth/offheight must be > 0"
        )
        if self.object_rgba is not None:
            require(
                len(self.object_rgba) == 4 and all(0 <= v <= 1 for v in self.object_rgba),
                f"SceneConfig.object_rgba must be 4 numbers in [0, 1], got {self.object_rgba!r}",
            )

    def randomized(self, rng: np.random.Generator, *, object_colour: bool = True) -> SceneConfig:
        """A randomly varied copy for dataset generation (render settings kept).

        Draws, in a fixed order: floor and backdrop textures (kind, two colours, repeat,
        contrast, grain, seed), the backdrop distance (3–6 m), the key light's direction
        (elevation 35–80°, any azimuth), intensity (0.4–1.0) and warmth, the fill light's
        intensity, ambient level (0.15–0.5), the thrower's colours and, if ``object_colour``, a
        saturated random object colour.
        """

        def colour(lo: float = 0.05, hi: float = 0.95) -> RGB:
            c = rng.uniform(lo, hi, 3)
            return (float(c[0]), float(c[1]), float(c[2]))

        def texture(repeat_lo: float, repeat_hi: float) -> TextureConfig:
            kind = TEXTURE_KINDS[int(rng.integers(len(TEXTURE_KINDS)))]
            return TextureConfig(
                kind=kind,
                rgb1=colour(),
                rgb2=colour(),
                repeat=float(rng.uniform(repeat_lo, repeat_hi)),
                contrast=float(rng.uniform(0.2, 1.0)),
                grain=float(rng.uniform(0.0, 0.12)),
                seed=int(rng.integers(2**31 - 1)),
            )

        floor = texture(0.2, 2.0)
        backdrop = texture(0.15, 1.0)
        dist = float(rng.uniform(3.0, 6.0))
        elev = math.radians(rng.uniform(35.0, 80.0))
        azim = rng.uniform(0.0, 2 * math.pi)
        d = (-math.cos(elev) * math.cos(azim), -math.cos(elev) * math.sin(azim), -math.sin(elev))
        inten = float(rng.uniform(0.4, 1.0))
        warm = float(rng.uniform(-0.1, 0.1))
        aim = (1.0, 0.0, 0.5)  # between the robot and the thrower
        key = LightConfig(
            pos_m=(aim[0] - 4 * d[0], aim[1] - 4 * d[1], aim[2] - 4 * d[2]),
            dir=d,
            diffuse=(inten * (1 + warm), inten, inten * (1 - warm)),
            castshadow=self.shadows,
        )
        fill_i = float(rng.uniform(0.0, 0.4))
        fill = LightConfig(
            pos_m=(-1.0, 1.0, 2.5),
            dir=(0.5, -0.3, -1.0),
            diffuse=(fill_i, fill_i, fill_i),
            castshadow=False,
        )
        amb = float(rng.uniform(0.15, 0.5))
        skin_tone = float(rng.uniform(0.25, 0.95))
        skin = (min(1.0, skin_tone + 0.1), 0.78 * skin_tone, 0.62 * skin_tone)
        shirt, trousers = colour(), colour(0.05, 0.6)
        obj_rgba = self.object_rgba
        if object_colour:
            hue = float(rng.uniform(0, 1))
            sat = float(rng.uniform(0.5, 1.0))
            val = float(rng.uniform(0.4, 1.0))
            r, g, b = _hsv_to_rgb(hue, sat, val)
            obj_rgba = (r, g, b, 1.0)
        return dataclasses.replace(
            self,
            floor=floor,
            backdrop=backdrop,
            backdrop_distance_m=dist,
            lights=(key, fill),
            ambient=(amb, amb, amb),
            skin_rgb=skin,
            shirt_rgb=shirt,
            trousers_rgb=trousers,
            object_rgba=obj_rgba,
        )


def _hsv_to_rgb(h: float, s: float, v: float) -> RGB:
    i = int(h * 6.0) % 6
    f = h * 6.0 - int(h * 6.0)
    p, q, t = v * (1 - s), v * (1 - s * f), v * (1 - s * (1 - f))
    return [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]


def _material(
    spec: mujoco.MjSpec, name: str, tex: TextureConfig, repeat_m: tuple[float, float]
) -> str:
    img = tex.image()
    t = spec.add_texture(name=f"{name}_tex", type=mujoco.mjtTexture.mjTEXTURE_2D)
    t.width, t.height, t.nchannel = img.shape[1], img.shape[0], 3
    t.data = img.tobytes()
    mat = spec.add_material(name=f"{name}_mat")
    textures = ["" for _ in range(int(mujoco.mjtTextureRole.mjNTEXROLE))]
    textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = f"{name}_tex"
    mat.textures = textures
    mat.texrepeat = list(repeat_m)
    mat.texuniform = True
    mat.specular = 0.1
    mat.shininess = 0.1
    mat.reflectance = 0.0
    return f"{name}_mat"


def _visual(body: mujoco.MjsBody, **kw: object) -> mujoco.MjsGeom:
    g = body.add_geom(**kw)
    g.contype = 0
    g.conaffinity = 0
    g.group = _VISUAL_GROUP
    return g


def add_thrower_bodies(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    """The thrower's person, arm and hand as mocap bodies (visual only).

    The arm is drawn :data:`~quadcatch.sim.thrower.ARM_LENGTH_M` long, the default hand-arc
    radius of :class:`~quadcatch.sim.thrower.ThrowConfig`.
    """
    arm_length_m = ARM_LENGTH_M
    skin = [*cfg.skin_rgb, 1.0]
    shirt = [*cfg.shirt_rgb, 1.0]
    trousers = [*cfg.trousers_rgb, 1.0]
    cap, box, sph, ell = (
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        mujoco.mjtGeom.mjGEOM_BOX,
        mujoco.mjtGeom.mjGEOM_SPHERE,
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    )
    # person: origin at the right (throwing) shoulder, z up, x = away from the robot.
    # The person faces the robot (−x), so the throwing right shoulder is on +y of C.
    person = spec.worldbody.add_body(name=PERSON_BODY, mocap=True, pos=[4.0, 0.0, 1.5])
    _visual(person, type=box, size=[0.11, 0.2, 0.3], pos=[0.05, -0.2, -0.28], rgba=shirt)
    _visual(person, type=sph, size=[0.1, 0, 0], pos=[0.05, -0.2, 0.17], rgba=skin)
    _visual(person, type=cap, size=[0.055, 0.06, 0], pos=[0.05, -0.2, 0.05], rgba=skin)
    for y in (-0.1, -0.3):
        _visual(person, type=cap, size=[0.07, 0.65, 0], pos=[0.05, y, -1.2], rgba=trousers)
    _visual(person, type=cap, size=[0.045, 0.25, 0], pos=[0.05, -0.44, -0.3], rgba=shirt)
    # arm: origin at the shoulder, +z towards the object's centre, x along the hand's motion;
    # the forearm ends at the wrist, behind the object
    arm = spec.worldbody.add_body(name=ARM_BODY, mocap=True, pos=[4.0, 0.0, 1.5])
    _visual(
        arm,
        type=cap,
        size=[0.045, 0, 0],
        fromto=[0, 0, 0, -0.085, 0, arm_length_m - 0.15],
        rgba=shirt,
    )
    # hand: origin at the object's centre, z = behind the object (against the motion),
    # x = along the arm (away from the shoulder)
    hand = spec.worldbody.add_body(name=HAND_BODY, mocap=True, pos=[4.0, 0.0, 1.0])
    _visual(hand, type=ell, size=[0.075, 0.045, 0.018], pos=[-0.04, 0, 0.085], rgba=skin)
    _visual(
        hand,
        type=cap,
        size=[0.013, 0.03, 0],
        pos=[-0.02, 0.055, 0.045],
        quat=[0.924, 0.383, 0, 0],
        rgba=skin,
    )
    _visual(
        hand,
        type=cap,
        size=[0.035, 0.06, 0],
        pos=[-0.13, 0, 0.08],
        quat=[0.707, 0, 0.707, 0],
        rgba=skin,
    )


def add_scene(spec: mujoco.MjSpec, cfg: SceneConfig | None = None) -> None:
    """Add floor/backdrop textures, lights, the thrower and external cameras (see module doc).

    Call it after :func:`quadcatch.sim.objects.add_object` if ``cfg.object_rgba`` should
    recolour the object. Uses the spec's ``floor`` plane if it has one, else adds one.
    """
    cfg = cfg or SceneConfig()
    # render settings
    spec.visual.quality.shadowsize = cfg.shadowsize if cfg.shadows else 0
    spec.visual.quality.offsamples = cfg.offsamples
    spec.visual.global_.offwidth = max(cfg.offwidth, int(spec.visual.global_.offwidth))
    spec.visual.global_.offheight = max(cfg.offheight, int(spec.visual.global_.offheight))
    spec.visual.headlight.ambient = list(cfg.ambient)
    spec.visual.headlight.diffuse = list(cfg.headlight_diffuse)
    spec.visual.headlight.specular = [0.1, 0.1, 0.1]
    spec.visual.map.znear = 0.01  # × extent: near clip well below the depth camera's min range

    floor_mat = _material(spec, "floor", cfg.floor, (cfg.floor.repeat, cfg.floor.repeat))
    floor = spec.geom(FLOOR_GEOM)
    if floor is None:
        floor = spec.worldbody.add_geom(
            name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[8.0, 8.0, 0.05]
        )
    floor.material = floor_mat
    floor.rgba = [1.0, 1.0, 1.0, 1.0]

    wall_mat = _material(spec, "backdrop", cfg.backdrop, (cfg.backdrop.repeat, cfg.backdrop.repeat))
    h = cfg.wall_height_m
    dx, dy = cfg.backdrop_distance_m, cfg.side_wall_distance_m
    walls = spec.worldbody.add_body(name="backdrop")
    box = mujoco.mjtGeom.mjGEOM_BOX
    for name, pos, size in (
        ("backdrop_back", [dx, 0.0, 0.5 * h], [0.02, dy, 0.5 * h]),
        ("backdrop_left", [0.5 * (dx - 2.0), dy, 0.5 * h], [0.5 * (dx + 2.0), 0.02, 0.5 * h]),
        ("backdrop_right", [0.5 * (dx - 2.0), -dy, 0.5 * h], [0.5 * (dx + 2.0), 0.02, 0.5 * h]),
        ("backdrop_rear", [-2.0, 0.0, 0.5 * h], [0.02, dy, 0.5 * h]),
    ):
        g = _visual(walls, name=name, type=box, pos=pos, size=size)
        g.material = wall_mat
        g.rgba = [1.0, 1.0, 1.0, 1.0]

    for i, light in enumerate(cfg.lights):
        spec.worldbody.add_light(
            name=f"scene_light{i}",
            pos=list(light.pos_m),
            dir=list(light.dir),
            diffuse=list(light.diffuse),
            specular=[0.15, 0.15, 0.15],
            castshadow=bool(light.castshadow and cfg.shadows),
            cutoff=light.cutoff_deg,
            type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
            if light.directional
            else mujoco.mjtLightType.mjLIGHT_SPOT,
        )

    add_thrower_bodies(spec, cfg)

    # external views (world frame; the robot kneels at the origin facing +x)
    side = spec.worldbody.add_camera(name="external_side", pos=[1.1, -2.6, 0.9])
    side.quat = list(_cam_quat(np.array([1.0, 0.0, 0.55]) - np.array([1.1, -2.6, 0.9])))
    side.fovy = 50.0
    front = spec.worldbody.add_camera(name="external_front", pos=[-1.2, -0.9, 1.3])
    front.quat = list(_cam_quat(np.array([1.2, 0.0, 0.7]) - np.array([-1.2, -0.9, 1.3])))
    front.fovy = 55.0

    if cfg.object_rgba is not None:
        g = spec.geom(OBJECT_GEOM)
        if g is not None:
            g.rgba = list(cfg.object_rgba)


def _cam_quat(forward: np.ndarray) -> np.ndarray:
    """Quaternion of a MuJoCo camera (looks along its −z, y up) looking along ``forward``."""
    f = forward / np.linalg.norm(forward)
    z = -f
    x = np.cross(np.array([0.0, 0.0, 1.0]), z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.column_stack([x, y, z]).ravel())
    return q
