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

Backgrounds come in *families* (:mod:`quadcatch.detector_tools.appearance`, with the textures
and the post-processing): ``TRAIN_BACKGROUNDS`` for the train/val splits, ``TEST_BACKGROUNDS``
(held out) for the test split — backgrounds not seen in training.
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
from quadcatch.detector_tools.appearance import (
    LABEL_FAMILIES,
    SCENE_BACKGROUND,
    TEST_BACKGROUNDS,
    camouflage_patch,
    procedural_texture,
    random_colour,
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

#: share of training scenes (train/val backgrounds only) whose thrower wears the object's colour:
#: the camouflaged-in-the-hand frames that the held-out test split showed to be the hardest
CAMOUFLAGE_FRACTION: Final[float] = 0.15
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
        background: a background family (``appearance.ALL_TRAIN_BACKGROUNDS`` or a held-out one).
        object_camouflage: probability that a re-textured training scene prints the object with a
            patch of its own wall or floor texture (see
            :func:`~quadcatch.detector_tools.appearance.camouflage_patch`), so that the network must
            find the box by its edges and shading rather than by its contrast with the background; 0
            (the default) draws nothing, and the scene is the one earlier releases rendered from the
            same generator.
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
                rgba=[*random_colour(rng), 1.0],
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
                spec, "label", procedural_texture(str(rng.choice(LABEL_FAMILIES)), rng, 32), (1, 1)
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
