"""Motion proposals from consecutive frames (quadcatch.perception.motion)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from quadcatch.errors import ConfigError, InputError
from quadcatch.perception.motion import MotionConfig, MotionProposer, _dilate3x3


def frame_with_square(u: int, v: int, side: int = 12, value: int = 200) -> np.ndarray:
    rgb = np.full((480, 640, 3), 40, np.uint8)
    rgb[v : v + side, u : u + side] = value
    return rgb


def test_first_frame_gives_none_then_nothing_moved_gives_empty():
    mp = MotionProposer()
    rgb = frame_with_square(100, 100)
    assert mp.update(rgb) is None
    assert mp.update(rgb.copy()) == []
    mp.reset()
    assert mp.update(rgb) is None


def test_a_moved_square_is_proposed_around_its_old_and_new_position():
    mp = MotionProposer()
    mp.update(frame_with_square(300, 200))
    (p,) = mp.update(frame_with_square(316, 196))
    u, v = p.center_uv
    # the old square spans u 300-312, the new 316-328: the region covers both (± a cell)
    assert 300 - 8 <= u - p.size_wh[0] / 2 <= 300 and 328 <= u + p.size_wh[0] / 2 <= 328 + 8
    assert 196 - 8 <= v - p.size_wh[1] / 2 <= 196 and 212 <= v + p.size_wh[1] / 2 <= 212 + 8
    assert p.n_cells >= 4


def test_largest_regions_first_and_at_most_max_proposals():
    a = frame_with_square(50, 50, side=8)
    a[300:340, 400:440] = 200  # a large square too
    a[100:104, 600:604] = 200  # and a tiny one
    b = np.full_like(a, 40)
    mp = MotionProposer(MotionConfig(max_proposals=2))
    mp.update(a)
    props = mp.update(b)
    assert len(props) == 2
    assert props[0].center_uv == pytest.approx((420, 320), abs=6)
    assert props[1].center_uv == pytest.approx((54, 54), abs=6)
    assert props[0].n_cells > props[1].n_cells


def test_camera_motion_or_a_global_change_gives_none():
    mp = MotionProposer()
    T = np.eye(4)
    mp.update(frame_with_square(300, 200), T)
    T2 = T.copy()
    T2[0, 3] = 0.01  # the camera moved 1 cm
    assert mp.update(frame_with_square(310, 200), T2) is None
    c, s = np.cos(0.01), np.sin(0.01)
    T3 = T2.copy()
    T3[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]  # turned 0.01 rad
    assert mp.update(frame_with_square(310, 200), T3) is None
    assert mp.update(frame_with_square(320, 200), T3) is not None  # still: proposals again
    brighter = np.full((480, 640, 3), 90, np.uint8)  # the exposure changed everywhere
    assert mp.update(brighter, T3) is None
    mp.update(frame_with_square(0, 0))
    assert mp.update(np.zeros((240, 320, 3), np.uint8)) is None  # another size


def test_changes_below_the_threshold_are_not_motion():
    rng = np.random.default_rng(0)
    base = np.full((480, 640, 3), 120, np.int16)
    mp = MotionProposer()
    for _ in range(3):  # camera noise of σ = 3 grey levels
        noisy = np.clip(base + rng.normal(0, 3, base.shape), 0, 255).astype(np.uint8)
        out = mp.update(noisy)
    assert out == []


def test_bad_input_and_config():
    with pytest.raises(InputError, match="RGB"):
        MotionProposer().update(np.zeros((480, 640), np.uint8))
    with pytest.raises(ConfigError, match="stride_px"):
        MotionConfig(stride_px=0)
    with pytest.raises(ConfigError, match="threshold"):
        MotionConfig(threshold=300)
    with pytest.raises(ConfigError, match="max_changed_fraction"):
        MotionConfig(max_changed_fraction=0.0)
    with pytest.raises(ConfigError, match="max_proposals"):
        MotionConfig(max_proposals=0)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30), st.integers(1, 30), st.integers(0, 2**32 - 1))
def test_dilate3x3_is_scipy_binary_dilation(h, w, seed):
    m = np.random.default_rng(seed).random((h, w)) < 0.1
    expected = ndimage.binary_dilation(m, structure=np.ones((3, 3), bool))
    np.testing.assert_array_equal(_dilate3x3(m), expected)


@settings(max_examples=40, deadline=None)
@given(st.integers(20, 600), st.integers(20, 440), st.integers(-20, 20), st.integers(-20, 20))
def test_the_proposal_contains_the_moved_object(u, v, du, dv):
    # a move shorter than the sub-sampling stride can fall between the sampled pixels
    assume(max(abs(du), abs(dv)) >= MotionConfig().stride_px or du == dv == 0)
    mp = MotionProposer()
    mp.update(frame_with_square(u, v))
    props = mp.update(frame_with_square(u + du, v + dv))
    if du == dv == 0:
        assert props == []
        return
    # the new square's centre lies in a proposal (the old and new positions are one region, or
    # two when the move is longer than the square)
    nu, nv = u + du + 6, v + dv + 6
    assert any(
        abs(nu - p.center_uv[0]) <= p.size_wh[0] / 2
        and abs(nv - p.center_uv[1]) <= p.size_wh[1] / 2
        for p in props
    )
