"""The Rerun recording of the pipeline: covariance ellipsoids, predicted paths, the missing-SDK
message, and a recording of a stand-in pipeline read back with the SDK's RRD reader."""

from __future__ import annotations

import builtins
from types import SimpleNamespace

import numpy as np
import pytest

from quadcatch.catching import recording
from quadcatch.catching.estimator import FrameOutcome
from quadcatch.errors import ConfigError
from quadcatch.perception.camera import Intrinsics
from quadcatch.perception.frame import Frame
from quadcatch.perception.measurement import Measurement
from rrd_reading import read_rrd


def test_the_covariance_ellipsoid_has_the_principal_axes_and_sigmas():
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90° about z
    cov = R @ np.diag([1e-4, 4e-4, 9e-4]) @ R.T
    half, q = recording.covariance_ellipsoid(cov, sigmas=2.0)
    from scipy.spatial.transform import Rotation

    M = Rotation.from_quat(q).as_matrix()
    # the ellipsoid's matrix from half sizes and rotation is the 2σ covariance
    assert M @ np.diag(half**2) @ M.T == pytest.approx(4.0 * cov, abs=1e-12)
    assert sorted(half) == pytest.approx([0.02, 0.04, 0.06])


def test_the_predicted_path_follows_the_coefficients_and_stops_behind_the_body():
    pred = {"t0": 1.0, "coefficients": {"x": [-4.0, 2.0], "y": [0.0, 0.0],
                                        "z": [-4.905, 1.0, 0.0]}}  # fmt: skip
    P = recording.predicted_path(pred, 1.1)
    assert P[0] == pytest.approx([2.0 - 0.4, 0.0, 0.1 - 4.905 * 0.01])
    assert P[-2, 0] >= 0.0 > P[-1, 0]  # cut one point behind the body (x < 0)


def test_a_missing_sdk_names_the_extra_to_install(monkeypatch):
    real = builtins.__import__

    def no_rerun(name, *a, **k):
        if name == "rerun" or name.startswith("rerun."):
            raise ImportError("No module named 'rerun'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_rerun)
    with pytest.raises(ConfigError, match=r'pip install "quadcatch\[viz\]"'):
        recording.import_rerun()


class StandInController:
    def __init__(self):
        self.closed = False
        self.t_close_s = None
        self.center_C_m = np.array([0.2, 0.0, -0.05])

    def feet_desired_C(self, t):
        return {"FR": np.array([0.2, -0.05, -0.05]), "FL": np.array([0.2, 0.05, -0.05])}


def _frame(i: int, t: float, rgb: bool) -> Frame:
    K = Intrinsics(fx=200.0, fy=200.0, ppx=80.0, ppy=60.0, width=160, height=120)
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # optical → C
    image = np.full((120, 160, 3), 90, np.uint8) if rgb else None
    return Frame(i, t, t + 0.05, image, None, K, T, truth_p_C_m=np.array([2.0 - t, 0.0, 0.1]))


@pytest.mark.parametrize("rendered", [True, False])
def test_a_recording_of_a_stand_in_pipeline_reads_back(tmp_path, rendered):
    """Three frames through a tapped stand-in locator, ticks in between: every measurement,
    ellipsoid, path, catch point, image (or the oracle's note) and tick is in the file."""

    class Locator:
        def locate(self, frame):
            p = np.asarray(frame.truth_p_C_m)
            box = (70.0, 50.0, 90.0, 70.0) if rendered else None
            return Measurement(frame.t_capture_s, frame.t_available_s, p, np.eye(3) * 1e-4,
                               source="stand-in", bbox_xyxy=box, confidence=0.9)  # fmt: skip

    pipe = SimpleNamespace(locator=Locator(), outcomes=[], controller=StandInController(),
                           cfg=SimpleNamespace(method="plane"))  # fmt: skip
    path = tmp_path / "r.rrd"
    rec = recording.PipelineRecording(path, flush_ticks=7)
    rec.attach(pipe)
    pred = {"t0": 0.0, "coefficients": {"x": [-4.0, 2.0], "y": [0.0, 0.0], "z": [-4.9, 1, 0]}}
    for k in range(30):
        t = 0.01 * k
        if k % 10 == 0:
            f = _frame(k // 10, t, rendered)
            m = pipe.locator.locate(f)
            pipe.outcomes.append(FrameOutcome(m, t + 0.06, True, True, pred,
                                              np.array([0.2, 0.0, 0.0]), 0.5, None))  # fmt: skip
        if k == 25:
            pipe.controller.closed, pipe.controller.t_close_s = True, t
        rec.on_tick(t, pipe, {"world/contacts": np.zeros((k % 2, 3))})
    rec.close({"success": True})
    rows, timelines = read_rrd(path)
    assert timelines == {recording.TIMELINE}
    for entity in ("measurements", "covariance"):
        assert rows[f"/world/object/{entity}"] == 3
    assert rows["/world/prediction/path"] == rows["/world/prediction/catch_point"] == 3
    assert rows["/world/robot/closed"] == 30 and rows["/world/contacts"] == 30
    assert rows["/world/robot/feet/desired"] == 30 + 1  # + its static style
    assert rows["/world/robot/feet/catch_target"] == 1
    assert rows["/events"] == 4  # throw start, first catch point, closing, result
    if rendered:
        assert rows["/world/camera/image"] == 3 + 1  # + the static pinhole
        assert rows["/world/camera/image/detection"] == 3
        assert "/notes" not in rows
    else:
        assert rows["/world/camera/image"] == 1  # only the pinhole: no image to show
        assert "/world/camera/image/detection" not in rows  # no box, and nothing to clear
        assert rows["/notes"] == 1
        assert rows["/world/camera/image/centre"] == 3


def test_the_measured_feet_are_the_kinematics_placed_by_the_pose_estimate():
    from quadcatch.robot.rig import load_rig

    rig = load_rig()
    state = SimpleNamespace(
        t_s=0.0, q_rad=np.asarray(rig.settled_q_rad, float), dq_rad_s=np.zeros(12),
        imu_quat_wxyz=np.array([1.0, 0.0, 0.0, 0.0]),
    )  # fmt: skip
    feet = recording.MeasuredFeet(rig.T_C_trunk0)(state)
    from quadcatch.robot.kinematics import foot_position

    T = np.asarray(rig.T_C_trunk0)
    expect = T[:3, :3] @ foot_position("FR", state.q_rad[:3]) + T[:3, 3]
    assert feet.shape == (2, 3) and feet[0] == pytest.approx(expect, abs=1e-9)
    assert feet[1, 1] > feet[0, 1]  # FL is left of FR
