"""Dataset: label decisions from masks (occlusion, border cuts, specks), the YOLO label format, the
exact silhouette area, configuration errors, and a tiny rendered dataset (splits, held-out object
and backgrounds, empty frames, determinism)."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.conventions import OBJECTS
from quadcatch.detector_tools.appearance import (
    ALL_TRAIN_BACKGROUNDS,
    EXTRA_TRAIN_BACKGROUNDS,
    SCENE_BACKGROUND,
    TEST_BACKGROUNDS,
    TRAIN_BACKGROUNDS,
    camouflage_patch,
    procedural_texture,
)
from quadcatch.detector_tools.dataset import DatasetConfig, make_dataset, parse_objects
from quadcatch.detector_tools.labels import label_from_mask, parse_yolo_labels, read_meta, yolo_line
from quadcatch.detector_tools.render import silhouette_area_px
from quadcatch.errors import ConfigError, DataError, InputError
from quadcatch.perception.camera import Intrinsics


def test_label_box_is_the_tight_visible_pixel_box():
    mask = np.zeros((48, 64), bool)
    mask[10:20, 30:45] = True
    lab = label_from_mask(mask, silhouette_area_px=150.0)
    assert lab.kind == "box" and lab.xyxy == (30.0, 10.0, 45.0, 20.0)
    assert lab.n_visible_px == 150 and lab.visible_fraction == pytest.approx(1.0)


def test_label_occluded_and_border_cut_objects():
    mask = np.zeros((48, 64), bool)
    mask[10:20, 30:45] = True
    # a hand hides 60 % of the silhouette: still a box (the visible part) ...
    assert label_from_mask(mask, 150.0 / 0.4).kind == "box"
    # ... hiding 80 % makes it ambiguous (left out of the dataset)
    assert label_from_mask(mask, 150.0 / 0.2).kind == "ambiguous"
    # a sliver at the border: most of the silhouette lies outside the image
    edge = np.zeros((48, 64), bool)
    edge[10:20, 62:64] = True
    assert label_from_mask(edge, 150.0).kind == "ambiguous"
    # a speck: fine at full resolution, too small once down-scaled by 4
    speck = np.zeros((48, 64), bool)
    speck[5:9, 5:9] = True
    assert label_from_mask(speck, 16.0).kind == "box"
    assert label_from_mask(speck, 16.0, scale=0.25).kind == "ambiguous"
    assert label_from_mask(np.zeros((4, 4), bool), 0.0).kind == "empty"


@settings(max_examples=50, deadline=None)
@given(
    st.floats(0, 500),
    st.floats(0, 300),
    st.floats(1, 100),
    st.floats(1, 100),
    st.integers(16, 1280),
    st.integers(16, 720),
)
def test_yolo_label_round_trip(x, y, w, h, width, height):
    x2, y2 = min(x + w, width), min(y + h, height)
    x, y = min(x, x2 - 0.5), min(y, y2 - 0.5)
    if x < 0 or y < 0:
        return
    back = parse_yolo_labels(yolo_line((x, y, x2, y2), width, height), width, height)
    np.testing.assert_allclose(back, [[x, y, x2, y2]], atol=1e-5 * max(width, height))


def test_parse_labels_rejects_foreign_lines():
    with pytest.raises(DataError, match="class cx cy w h"):
        parse_yolo_labels("0 0.5 0.5 0.1\n", 64, 48, "x.txt")
    with pytest.raises(DataError, match=r"x\.txt:2"):
        parse_yolo_labels("0 0.5 0.5 0.1 0.1\nbox 1 2 3 4\n", 64, 48, "x.txt")
    assert parse_yolo_labels("", 64, 48).shape == (0, 4)


def test_silhouette_area_of_a_face_on_box_is_its_projected_rectangle():
    K = Intrinsics(fx=500.0, fy=500.0, ppx=320.0, ppy=240.0, width=640, height=480)
    # face-on at 2 m: the front face (0.1 × 0.06 m) at z = 2 − 0.025 hides the back face
    area = silhouette_area_px((0.1, 0.06, 0.05), np.array([0.0, 0.0, 2.0]), np.eye(3), K)
    expected = (0.1 * 500 / 1.975) * (0.06 * 500 / 1.975)
    assert area == pytest.approx(expected, rel=1e-9)
    # behind the camera: no silhouette
    assert silhouette_area_px((0.1, 0.06, 0.05), np.array([0.0, 0.0, -1.0]), np.eye(3), K) == 0.0


def test_background_families_are_disjoint_and_render():
    assert not set(TRAIN_BACKGROUNDS) & set(TEST_BACKGROUNDS)
    rng = np.random.default_rng(0)
    for fam in (*TRAIN_BACKGROUNDS[1:], *TEST_BACKGROUNDS):
        img = procedural_texture(fam, rng, 32)
        assert img.shape == (32, 32, 3) and img.dtype == np.uint8
    with pytest.raises(ValueError, match="unknown background family"):
        procedural_texture("marble", rng)


def test_extra_training_families_render_varied_textures_and_never_a_held_out_one():
    assert not set(ALL_TRAIN_BACKGROUNDS) & set(TEST_BACKGROUNDS)
    assert set(TRAIN_BACKGROUNDS) < set(ALL_TRAIN_BACKGROUNDS)
    for fam in EXTRA_TRAIN_BACKGROUNDS:
        a = procedural_texture(fam, np.random.default_rng(1), 64)
        b = procedural_texture(fam, np.random.default_rng(1), 64)
        c = procedural_texture(fam, np.random.default_rng(2), 64)
        assert a.shape == (64, 64, 3) and a.dtype == np.uint8
        assert (a == b).all() and not (a == c).all(), fam  # seeded, and varies with the seed
        assert a.reshape(-1, 3).std(axis=0).max() > 5.0, fam  # a pattern, not a flat colour


def test_backgrounds_option_picks_the_training_families(tmp_path):
    with pytest.raises(ConfigError, match="held out"):
        DatasetConfig(backgrounds=("grid", "plaid"))
    with pytest.raises(ConfigError, match="unknown background"):
        DatasetConfig(backgrounds=("marble",))
    with pytest.raises(ConfigError, match="none given"):
        DatasetConfig(backgrounds=())
    cfg = DatasetConfig(
        n_images=6, seed=4, imgsz=64, width=128, height=96, frames_per_throw=2,
        split_fractions=(0.5, 0.0, 0.5), scene_fraction=0.0, backgrounds=("hexagons", "mixture"),
    )  # fmt: skip
    make_dataset(cfg, tmp_path / "d")
    assert {r["background"] for r in read_meta(tmp_path / "d", "train")} <= {"hexagons", "mixture"}
    assert {r["background"] for r in read_meta(tmp_path / "d", "test")} <= set(TEST_BACKGROUNDS)


def test_camouflage_dresses_the_thrower_in_the_object_colour_in_training_scenes_only(monkeypatch):
    import quadcatch.detector_tools.render as dr

    cfg = dr.RenderConfig(width=64, height=48)

    def scene(fam: str, fraction: float) -> dr.SceneConfig:
        monkeypatch.setattr(dr, "CAMOUFLAGE_FRACTION", fraction)
        s = dr.ThrowScene(cfg, np.random.default_rng(11), "B", fam)
        s.close()
        return s.scene_cfg

    camo = scene("clouds", 1.0)
    rgba = camo.object_rgba if camo.object_rgba is not None else OBJECTS["B"].rgba
    obj = np.asarray(rgba[:3])
    assert np.abs(np.asarray(camo.shirt_rgb) - obj).max() < 0.25
    # held-out test scenes never draw it, so the test split is what it was before it existed
    assert scene("rings", 1.0) == scene("rings", 0.0)


def test_camouflage_patch_is_a_resampled_window_of_the_texture():
    tex = procedural_texture("hexagons", np.random.default_rng(3), 128)
    a = camouflage_patch(tex, np.random.default_rng(5), 32)
    assert a.shape == (32, 32, 3) and a.dtype == np.uint8 and a.flags.c_contiguous
    assert (a == camouflage_patch(tex, np.random.default_rng(5), 32)).all()  # seeded
    colours = {tuple(c) for c in tex.reshape(-1, 3)}
    assert {tuple(c) for c in a.reshape(-1, 3)} <= colours  # nearest neighbour: no new colours
    # a window, not the whole texture: its pixels are one block of the source, in order
    hit = [
        (y, x)
        for y in range(128)
        for x in range(128)
        if (tex[y, x] == a[0, 0]).all() and (tex[y, x + 1 : x + 2] == a[0, 1:2]).all()
    ]
    assert hit


def test_object_camouflage_prints_the_object_with_its_own_surfaces_in_training_scenes_only():
    import mujoco

    import quadcatch.detector_tools.render as dr

    cfg = dr.RenderConfig(width=64, height=48)

    def scene(fam: str, p: float) -> dr.ThrowScene:
        return dr.ThrowScene(cfg, np.random.default_rng(11), "B", fam, object_camouflage=p)

    s = scene("grid", 1.0)
    gid = s.gid
    mat = mujoco.mj_id2name(s.model, mujoco.mjtObj.mjOBJ_MATERIAL, s.model.geom_matid[gid])
    assert s.object_camouflaged and mat == "camouflage_mat"
    tex_id = s.model.mat_texid[s.model.geom_matid[gid], mujoco.mjtTextureRole.mjTEXROLE_RGB]
    adr, n = s.model.tex_adr[tex_id], 32 * 32 * 3
    patch = s.model.tex_data[adr : adr + n].reshape(-1, 3)
    surfaces = set()
    for name in ("dr_floor_tex", "dr_wall_tex"):
        t = s.model.texture(name)
        lo = int(t.adr[0])
        pix = s.model.tex_data[lo : lo + int(t.nchannel[0] * t.width[0] * t.height[0])]
        surfaces |= {tuple(c) for c in pix.reshape(-1, 3)}
    assert {tuple(c) for c in patch} <= surfaces
    s.close()
    # held-out test scenes and the simulator's own textures never draw it; 0 draws nothing,
    # so the default scene is the one rendered before the option existed
    for fam in ("rings", dr.SCENE_BACKGROUND):
        t = scene(fam, 1.0)
        assert not t.object_camouflaged
        t.close()
    a, b = scene("clouds", 0.0), dr.ThrowScene(cfg, np.random.default_rng(11), "B", "clouds")
    assert not a.object_camouflaged
    assert (a.render(0.1).rgb == b.render(0.1).rgb).all()
    a.close()
    b.close()
    with pytest.raises(ValueError, match="object_camouflage"):
        scene("grid", 1.5)


def test_empty_frames_can_show_the_empty_hand_mid_throw():
    import quadcatch.detector_tools.render as dr

    s = dr.ThrowScene(dr.RenderConfig(width=128, height=96), np.random.default_rng(2), "A", "dots")
    rest, moving = s.render(None), s.render(None, arm_t_s=-0.1)
    s.close()
    assert not rest.mask.any() and not moving.mask.any()  # no object in either
    assert (rest.rgb != moving.rgb).any()  # the arm moved


def test_dataset_camouflage_and_moving_empty_options(tmp_path):
    for name in ("object_camouflage_fraction", "moving_empty_fraction"):
        with pytest.raises(ConfigError, match=name):
            DatasetConfig(**{name: 1.5})
    base = dict(n_images=8, seed=6, imgsz=64, width=128, height=96, frames_per_throw=2)
    base.update(split_fractions=(0.5, 0.0, 0.5), scene_fraction=0.0, empty_fraction=0.25)
    make_dataset(DatasetConfig(**base), tmp_path / "off")
    cfg = DatasetConfig(**base, object_camouflage_fraction=1.0, moving_empty_fraction=1.0)
    make_dataset(cfg, tmp_path / "on")
    off, on = read_meta(tmp_path / "off", "train"), read_meta(tmp_path / "on", "train")
    assert not any("object_camouflaged" in r or "arm_t_s" in r for r in off)
    assert all(r["object_camouflaged"] for r in on)  # every scene is re-textured here
    empties = [r for r in on if r["kind"] == "empty"]
    assert empties and all(r["arm_t_s"] is not None for r in empties)
    assert all(r["arm_t_s"] is None for r in on if r["kind"] == "box")
    # the held-out test split is the same with or without them (less the two new keys)
    test_on = read_meta(tmp_path / "on", "test")
    assert not any(r.pop("object_camouflaged") or r.pop("arm_t_s") for r in test_on)
    assert read_meta(tmp_path / "off", "test") == test_on


def test_dataset_config_errors():
    with pytest.raises(ConfigError, match="both training and test"):
        DatasetConfig(objects=("A", "D"))
    with pytest.raises(ConfigError, match="unknown object"):
        DatasetConfig(objects=("Z",))
    with pytest.raises(ConfigError, match="multiple of 32"):
        DatasetConfig(imgsz=300)
    with pytest.raises(ConfigError, match="sum"):
        DatasetConfig(split_fractions=(0.5, 0.2, 0.2))
    with pytest.raises(ConfigError, match="scene_fraction"):
        DatasetConfig(scene_fraction=1.5)
    with pytest.raises(ConfigError, match="comma-separated"):
        parse_objects("A,,X")
    assert parse_objects("a, b") == ("A", "B")
    assert DatasetConfig(n_images=100).split_counts() == {"train": 70, "val": 15, "test": 15}
    only_test = DatasetConfig(n_images=50, split_fractions=(0.0, 0.0, 1.0)).split_counts()
    assert only_test == {"train": 0, "val": 0, "test": 50}


def _digest(root) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file() and p.name not in ("dataset.json", "data.yaml"):  # absolute paths, time
            h.update(p.relative_to(root).as_posix().encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def test_tiny_rendered_dataset_splits_and_determinism(tmp_path):
    cfg = DatasetConfig(
        n_images=12, seed=3, imgsz=64, width=128, height=96, frames_per_throw=3, empty_fraction=0.2
    )
    s1 = make_dataset(cfg, tmp_path / "a")
    counts = cfg.split_counts()
    for split, n in counts.items():
        assert s1["splits"][split]["images"] == n
        assert len(list((tmp_path / "a" / "images" / split).glob("*.png"))) == n
        assert len(list((tmp_path / "a" / "labels" / split).glob("*.txt"))) == n
    train = read_meta(tmp_path / "a", "train")
    test = read_meta(tmp_path / "a", "test")
    assert {r["object"] for r in train} <= {"A", "B", "C"}
    assert {r["object"] for r in test} == {"D"}
    assert {r["background"] for r in test} <= set(TEST_BACKGROUNDS)
    assert {r["background"] for r in train} <= set(TRAIN_BACKGROUNDS)
    assert sum(r["kind"] == "empty" for r in train) == round(counts["train"] * 0.2)
    for r in train:  # labels agree with the meta records, empty frames have empty label files
        text = (tmp_path / "a" / r["image"].replace("images", "labels")).with_suffix(".txt")
        boxes = parse_yolo_labels(text.read_text(), 64, 48)
        assert len(boxes) == (r["kind"] == "box")
        if r["kind"] == "box":
            np.testing.assert_allclose(boxes[0], r["box_xyxy"], atol=1e-3)
    assert all("depth" in r for r in test)  # test frames carry depth for the locator
    yaml = (tmp_path / "a" / "data.yaml").read_text()
    assert "names:\n  0: box" in yaml and "test: images/test" in yaml
    record = json.loads((tmp_path / "a" / "dataset.json").read_text())
    import mujoco

    assert record["versions"]["mujoco"] == mujoco.__version__  # what the bytes depend on
    # same seed, same bytes
    make_dataset(cfg, tmp_path / "b")
    assert _digest(tmp_path / "a") == _digest(tmp_path / "b")
    with pytest.raises(InputError, match="not empty"):
        make_dataset(cfg, tmp_path / "a")


def test_scene_fraction_sets_the_share_of_scenes_keeping_their_own_textures(tmp_path):
    base = dict(n_images=8, seed=5, imgsz=64, width=128, height=96, frames_per_throw=2)
    base["split_fractions"] = (0.5, 0.0, 0.5)
    make_dataset(DatasetConfig(**base, scene_fraction=1.0), tmp_path / "all")
    make_dataset(DatasetConfig(**base, scene_fraction=0.0), tmp_path / "none")
    assert {r["background"] for r in read_meta(tmp_path / "all", "train")} == {SCENE_BACKGROUND}
    assert SCENE_BACKGROUND not in {r["background"] for r in read_meta(tmp_path / "none", "train")}
    # the test split's held-out scenes do not depend on it
    assert read_meta(tmp_path / "all", "test") == read_meta(tmp_path / "none", "test")


def test_blur_and_exposure_post_processing():
    from quadcatch.detector_tools.appearance import gaussian_blur, post_process

    flat = np.full((20, 30, 3), 90, np.uint8)
    assert np.array_equal(gaussian_blur(flat, 1.2), flat)  # a blur keeps a constant image
    edge = np.zeros((20, 30, 3), np.uint8)
    edge[:, 15:] = 200
    out = gaussian_blur(edge, 1.0).astype(float)
    assert 0 < out[10, 14, 0] < 200 and 0 < out[10, 15, 0] < 200  # the step is smoothed
    assert abs(out.mean() - edge.mean()) < 1.0  # and its mean kept (edge padding)
    rng = np.random.default_rng(0)
    a = post_process(edge, np.random.default_rng(1))
    b = post_process(edge, np.random.default_rng(1))
    assert np.array_equal(a, b) and a.dtype == np.uint8  # seeded
    assert not np.array_equal(post_process(edge, rng), edge)
