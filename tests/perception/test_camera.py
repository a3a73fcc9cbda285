"""Camera model: librealsense parity (against pyrealsense2 itself), the paper's Sec. III-B2
equations, round trips and every bad input."""

from __future__ import annotations

import math

import numpy as np
import pyrealsense2 as rs  # the dev extra installs it: a missing one must fail, not skip
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ConfigError, InvalidMeasurement
from quadcatch.perception.camera import (
    CameraPose,
    Intrinsics,
    check_pixel_depth,
    deproject,
    deproject_batch,
    project,
    silhouette_box_px,
)
from quadcatch.perception.measurement import Measurement, half_width_from_box

# D455-like colour coefficients (k1, k2, p1, p2, k3) of the magnitude real units report
COEFFS = (-0.0553, 0.0652, -0.0009, 0.0007, -0.0208)
MODELS = {
    "none": rs.distortion.none,
    "brown_conrady": rs.distortion.brown_conrady,
    "inverse_brown_conrady": rs.distortion.inverse_brown_conrady,
}


def make_K(model: str = "none", coeffs=COEFFS) -> Intrinsics:
    c = (0.0,) * 5 if model == "none" else coeffs
    return Intrinsics(386.2, 385.7, 321.4, 238.9, 640, 480, model=model, coeffs=c)


def to_rs(K: Intrinsics):
    i = rs.intrinsics()
    i.width, i.height = K.width, K.height
    i.fx, i.fy, i.ppx, i.ppy = K.fx, K.fy, K.ppx, K.ppy
    i.model = MODELS[K.model]
    i.coeffs = list(K.coeffs)
    return i


# --- librealsense parity --------------------------------------------------------------------------
@pytest.mark.parametrize("model", list(MODELS))
def test_deproject_matches_pyrealsense2(model):
    K = make_K(model)
    ri = to_rs(K)
    rng = np.random.default_rng(3)
    for _ in range(200):
        u, v = rng.uniform(-0.5, 639.4), rng.uniform(-0.5, 479.4)
        d = rng.uniform(0.3, 6.0)
        ours = deproject(K, u, v, d)
        theirs = np.array(rs.rs2_deproject_pixel_to_point(ri, [u, v], d))
        # librealsense computes in float32: agreement to float32 precision
        np.testing.assert_allclose(ours, theirs, rtol=2e-6, atol=2e-6 * d)


@pytest.mark.parametrize("model", list(MODELS))
def test_project_matches_pyrealsense2(model):
    K = make_K(model)
    ri = to_rs(K)
    rng = np.random.default_rng(4)
    for _ in range(200):
        z = rng.uniform(0.5, 5.0)
        p = np.array([rng.uniform(-0.8, 0.8) * z, rng.uniform(-0.6, 0.6) * z, z])  # in view
        u, v = project(K, p)
        ru, rv = rs.rs2_project_point_to_pixel(ri, p.tolist())
        assert u == pytest.approx(ru, abs=1e-3) and v == pytest.approx(rv, abs=1e-3)


def test_from_rs_converts_every_field():
    K = make_K("inverse_brown_conrady")
    back = Intrinsics.from_rs(to_rs(K))
    assert back.model == "inverse_brown_conrady"
    assert (back.width, back.height) == (640, 480)
    np.testing.assert_allclose(
        [back.fx, back.fy, back.ppx, back.ppy], [K.fx, K.fy, K.ppx, K.ppy], rtol=1e-6
    )
    np.testing.assert_allclose(back.coeffs, K.coeffs, rtol=1e-6)


def test_from_rs_rejects_models_we_do_not_handle():
    ri = to_rs(make_K())
    ri.model = rs.distortion.ftheta
    with pytest.raises(ConfigError, match="ftheta"):
        Intrinsics.from_rs(ri)


# --- conventions --------------------------------------------------------------------------------
def test_from_hfov_is_square_and_centred():
    K = Intrinsics.from_hfov(640, 480, 90.0)
    assert K.fx == K.fy == pytest.approx(320.0)
    assert (K.ppx, K.ppy) == (319.5, 239.5)
    # the image edges lie at ±hfov/2
    p = deproject(K, -0.5, K.ppy, 1.0)
    assert math.degrees(math.atan2(-p[0], p[2])) == pytest.approx(45.0)


@settings(max_examples=60, deadline=None)
@given(
    model=st.sampled_from(list(MODELS)),
    u=st.floats(-0.5, 639.0),
    v=st.floats(-0.5, 479.0),
    d=st.floats(0.2, 6.0),
)
def test_project_inverts_deproject(model, u, v, d):
    K = make_K(model)
    pu, pv = project(K, deproject(K, u, v, d))
    assert pu == pytest.approx(u, abs=1e-6) and pv == pytest.approx(v, abs=1e-6)


@settings(max_examples=60, deadline=None)
@given(
    xn=st.floats(-0.8, 0.8),
    yn=st.floats(-0.6, 0.6),
    z=st.floats(0.5, 5.0),
)
def test_deproject_inverts_project(xn, yn, z):
    K = make_K("none")
    x, y = xn * z, yn * z
    u, v = project(K, [x, y, z])
    np.testing.assert_allclose(deproject(K, u, v, z, max_range_m=10.0), [x, y, z], atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(
    theta=st.floats(-0.8, 0.8),
    u=st.floats(0.0, 639.0),
    v=st.floats(0.0, 479.0),
    d=st.floats(0.3, 6.0),
)
def test_from_tilt_is_the_papers_three_equations(theta, u, v, d):
    K = make_K("none")
    p = CameraPose.from_tilt(theta).pixel_to_C(K, u, v, d)
    c, s = math.cos(theta), math.sin(theta)
    x = d * c - d * (v - K.ppy) / K.fy * s
    y = -d * (u - K.ppx) / K.fx  # the paper prints +; y points left in C (CONTRACT)
    z = -(d * s + d * (v - K.ppy) / K.fy * c)
    np.testing.assert_allclose(p, [x, y, z], atol=1e-12)


def test_from_tilt_axes():
    pose = CameraPose.from_tilt(0.0)
    # optical z (forward) → +x of C, optical x (right) → −y (y is left), optical y (down) → −z
    np.testing.assert_allclose(pose.R_C_cam @ [0, 0, 1], [1, 0, 0])
    np.testing.assert_allclose(pose.R_C_cam @ [1, 0, 0], [0, -1, 0])
    np.testing.assert_allclose(pose.R_C_cam @ [0, 1, 0], [0, 0, -1])
    down = CameraPose.from_tilt(math.radians(10))
    assert (down.R_C_cam @ [0, 0, 1])[2] < 0  # positive θ looks down


def test_pose_position_translates_and_round_trips():
    pose = CameraPose.from_tilt(0.3, (0.1, -0.2, 0.4))
    K = make_K()
    p = pose.pixel_to_C(K, 100.0, 300.0, 2.0)
    np.testing.assert_allclose(
        p - pose.p_C_cam, CameraPose.from_tilt(0.3).pixel_to_C(K, 100.0, 300.0, 2.0)
    )
    np.testing.assert_allclose(pose.to_cam(pose.to_C([0.3, 0.2, 1.5])), [0.3, 0.2, 1.5])
    T = pose.T
    np.testing.assert_allclose(T[:3, :3] @ [0.3, 0.2, 1.5] + T[:3, 3], pose.to_C([0.3, 0.2, 1.5]))
    again = CameraPose.from_T(T)
    np.testing.assert_allclose(again.R_C_cam, pose.R_C_cam)


# --- bad input ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("u", "v", "d", "reason"),
    [
        (100.0, 100.0, 0.0, "no_depth"),
        (100.0, 100.0, -1.0, "no_depth"),
        (100.0, 100.0, math.nan, "nan"),
        (100.0, 100.0, math.inf, "nan"),
        (math.nan, 100.0, 1.0, "nan"),
        (100.0, 100.0, 6.5, "out_of_range"),
        (-0.51, 100.0, 1.0, "outside_image"),
        (639.5, 100.0, 1.0, "outside_image"),
        (100.0, 479.5, 1.0, "outside_image"),
        (100.0, -3.0, 1.0, "outside_image"),
    ],
)
def test_bad_measurements_raise_with_reason(u, v, d, reason):
    K = make_K()
    with pytest.raises(InvalidMeasurement) as exc:
        deproject(K, u, v, d)
    assert exc.value.reason == reason
    with pytest.raises(InvalidMeasurement) as exc:
        CameraPose.from_tilt(0.1).pixel_to_C(K, u, v, d)
    assert exc.value.reason == reason
    assert check_pixel_depth(K, u, v, d) == reason


def test_batch_rejects_with_reasons_and_no_silent_values():
    K = make_K("brown_conrady")
    u = [10.0, 700.0, 20.0, 30.0, 40.0]
    v = [10.0, 10.0, 20.0, 30.0, 40.0]
    d = [1.0, 1.0, 0.0, math.nan, 9.0]
    b = deproject_batch(K, u, v, d)
    assert b.reasons == [None, "outside_image", "no_depth", "nan", "out_of_range"]
    assert b.ok.tolist() == [True, False, False, False, False]
    np.testing.assert_allclose(b.points_m[0], deproject(K, 10.0, 10.0, 1.0))
    assert np.all(np.isnan(b.points_m[1:]))
    with pytest.raises(ValueError, match="one length"):
        deproject_batch(K, [1.0, 2.0], [1.0], [1.0])


def test_project_refuses_points_behind_the_camera():
    K = make_K()
    with pytest.raises(InvalidMeasurement) as exc:
        project(K, [0.0, 0.0, -1.0])
    assert exc.value.reason == "behind_camera"
    with pytest.raises(InvalidMeasurement):
        project(K, [0.0, math.nan, 1.0])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"fx": 0.0},
        {"fy": -1.0},
        {"width": 0},
        {"height": 480.5},
        {"model": "ftheta"},
        {"coeffs": (0.0, 0.0)},
        {"ppx": math.nan},
    ],
)
def test_intrinsics_validation(kwargs):
    base = {"fx": 390.0, "fy": 390.0, "ppx": 320.0, "ppy": 240.0, "width": 640, "height": 480}
    base.update(kwargs)
    with pytest.raises(ConfigError):
        Intrinsics(**base)


def test_pose_validation():
    with pytest.raises(ConfigError, match="rotation"):
        CameraPose(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ConfigError, match="3×3"):
        CameraPose(np.eye(2))
    with pytest.raises(ConfigError, match="p_C_cam"):
        CameraPose(np.eye(3), np.array([0.0, math.nan, 0.0]))


def test_the_silhouette_box_of_a_face_on_box_is_its_front_face():
    K = Intrinsics(fx=500.0, fy=500.0, ppx=320.0, ppy=240.0, width=640, height=480)
    box = silhouette_box_px((0.1, 0.06, 0.05), np.array([0.0, 0.0, 2.0]), np.eye(3), K)
    assert box is not None
    hw, hh = 0.05 * 500 / 1.975, 0.03 * 500 / 1.975  # the front face at z = 2 − 0.025
    np.testing.assert_allclose(box, (320 - hw, 240 - hh, 320 + hw, 240 + hh), rtol=1e-12)
    assert silhouette_box_px((0.1, 0.06, 0.05), np.array([0.0, 0.0, -1.0]), np.eye(3), K) is None
    # the half-width it implies at the front face's depth is the box's own
    assert half_width_from_box(box, 1.975, K.fx) == pytest.approx(0.05, rel=1e-12)


@pytest.mark.parametrize(
    ("box", "depth", "fx"),
    [((10, 0, 10, 5), 1.0, 500.0), ((0, 0, 10, 5), 0.0, 500.0),
     ((0, 0, 10, 5), float("nan"), 500.0), ((0, 0, 10, 5), 1.0, 0.0),
     ((0, 0, float("inf"), 5), 1.0, 500.0)],
)  # fmt: skip
def test_no_half_width_from_an_empty_box_or_a_bad_depth(box, depth, fx):
    assert half_width_from_box(box, depth, fx) is None


def test_a_measured_width_must_be_positive_and_finite():
    for bad in (0.0, -0.01, float("nan")):
        with pytest.raises(ValueError, match="half_width_m"):
            Measurement(0.0, 0.1, p_C_m=np.zeros(3), half_width_m=bad)
