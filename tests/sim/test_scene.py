"""The scene: procedural textures, the randomisation hook, the thrower's visual bodies, and
that randomised scenes render differently."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.robot.go1_model import build_go1_spec
from quadcatch.sim.objects import OBJECT_GEOM, add_object
from quadcatch.sim.render import _Gl
from quadcatch.sim.scene import (
    EXTERNAL_CAMERAS,
    TEXTURE_KINDS,
    SceneConfig,
    TextureConfig,
    add_scene,
)
from quadcatch.sim.thrower import ARM_BODY, HAND_BODY, PERSON_BODY


@pytest.mark.parametrize("kind", TEXTURE_KINDS)
def test_textures_are_deterministic_images(kind):
    t = TextureConfig(kind=kind, rgb1=(0.9, 0.1, 0.1), rgb2=(0.1, 0.1, 0.9), seed=3)
    a, b = t.image(64), t.image(64)
    assert a.shape == (64, 64, 3) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    if kind != "flat":
        assert a.std() > 5  # a pattern, not a flat colour
        assert not np.array_equal(a, dataclasses.replace(t, seed=4).image(64)) or kind == "checker"


def test_contrast_zero_is_flat_rgb1():
    img = TextureConfig(kind="stripes", rgb1=(0.2, 0.4, 0.6), contrast=0.0, grain=0.0).image(32)
    np.testing.assert_array_equal(
        img, np.broadcast_to(np.array([51, 102, 153], np.uint8), img.shape)
    )


def test_randomized_is_seeded_and_varied():
    base = SceneConfig()
    a = base.randomized(np.random.default_rng(1))
    b = base.randomized(np.random.default_rng(1))
    c = base.randomized(np.random.default_rng(2))
    assert a == b
    assert a != c
    assert a.object_rgba is not None and a.object_rgba != c.object_rgba
    assert base.randomized(np.random.default_rng(1), object_colour=False).object_rgba is None
    kinds = {base.randomized(np.random.default_rng(s)).floor.kind for s in range(40)}
    assert kinds == set(TEXTURE_KINDS)
    assert (a.shadowsize, a.offsamples) == (base.shadowsize, base.offsamples)
    assert 3.0 <= a.backdrop_distance_m <= 6.0


def test_bad_scene_configs_fail_clearly():
    with pytest.raises(ConfigError, match="kind"):
        TextureConfig(kind="marble")
    with pytest.raises(ConfigError, match="rgb1"):
        TextureConfig(rgb1=(1.5, 0, 0))
    with pytest.raises(ConfigError, match="object_rgba"):
        SceneConfig(object_rgba=(1, 0, 0))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="shadowsize"):
        SceneConfig(shadowsize=8)


def test_add_scene_on_the_robot_spec():
    spec = build_go1_spec()
    add_object(spec, "C")
    add_scene(spec, SceneConfig(object_rgba=(0.1, 0.9, 0.1, 1.0), shadows=True, shadowsize=512))
    m = spec.compile()
    floor = m.geom("floor")
    assert floor.matid[0] >= 0  # the robot model's floor got the scene's material
    for name in (PERSON_BODY, ARM_BODY, HAND_BODY):
        b = m.body(name)
        assert m.body_mocapid[b.id] >= 0
        geoms = np.nonzero(m.geom_bodyid == b.id)[0]
        assert len(geoms) > 0
        assert np.all(m.geom_contype[geoms] == 0) and np.all(m.geom_conaffinity[geoms] == 0)
    for cam in EXTERNAL_CAMERAS:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, cam) >= 0
    np.testing.assert_allclose(m.geom(OBJECT_GEOM).rgba, (0.1, 0.9, 0.1, 1.0))
    assert m.vis.quality.shadowsize == 512
    assert any(m.light_castshadow)


def test_add_scene_on_a_bare_spec_adds_a_floor():
    spec = mujoco.MjSpec()
    add_scene(spec)
    m = spec.compile()
    assert m.geom("floor").type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    assert m.vis.quality.shadowsize == 0 and not any(m.light_castshadow)  # default: no shadows


def _render(cfg: SceneConfig) -> np.ndarray:
    spec = build_go1_spec()
    add_object(spec, "B")
    add_scene(spec, cfg)
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    gl = _Gl(m, 160, 120)
    try:
        gl.update(d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "external_side"))
        return gl.rgb_depth(False)[0]
    finally:
        gl.close()


def test_randomised_scenes_look_different():
    a = _render(SceneConfig())
    b = _render(SceneConfig().randomized(np.random.default_rng(11)))
    assert a.shape == b.shape == (120, 160, 3)
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 10
