"""The shared rotation helper (against MuJoCo and scipy) and the one JSON encoding."""

from __future__ import annotations

import dataclasses
import json
import math

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from quadcatch import jsonio
from quadcatch.geometry import OPTICAL_TO_MUJOCO_CAMERA, quat_to_matrix


@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda q: sum(v * v for v in q) > 1e-6))  # fmt: skip
def test_quaternions_give_rotations(q: list[float]) -> None:
    R = quat_to_matrix(np.array(q))
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_array_equal(quat_to_matrix(-np.array(q)), R)  # q and −q: one rotation


_QUATS = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda q: sum(v * v for v in q) > 1e-6
)


@given(_QUATS)
def test_quat_to_matrix_matches_mujoco_and_scipy(q: list[float]) -> None:
    R = quat_to_matrix(np.array(q))
    R_mj = np.zeros(9)
    mujoco.mju_quat2Mat(R_mj, np.array(q) / np.linalg.norm(q))  # MuJoCo takes a unit quaternion
    np.testing.assert_allclose(R, R_mj.reshape(3, 3), atol=1e-15)
    w, x, y, z = q
    np.testing.assert_allclose(R, Rotation.from_quat([x, y, z, w]).as_matrix(), atol=1e-14)
    np.testing.assert_array_equal(quat_to_matrix(tuple(q)), R)  # a tuple, as the constants are


@given(st.lists(_QUATS, min_size=1, max_size=8))
def test_a_batch_of_quaternions_is_bit_identical_to_one_at_a_time(qs: list[list[float]]) -> None:
    Q = np.array(qs)
    Rs = quat_to_matrix(Q)
    assert Rs.shape == (len(qs), 3, 3)
    for q, R in zip(Q, Rs, strict=True):
        np.testing.assert_array_equal(R, quat_to_matrix(q))
    assert quat_to_matrix(Q.reshape(1, -1, 4)).shape == (1, len(qs), 3, 3)


def test_a_zero_quaternion_is_refused_and_the_flip_is_its_own_inverse() -> None:
    with pytest.raises(ValueError, match="not a quaternion"):
        quat_to_matrix(np.zeros(4))
    with pytest.raises(ValueError, match="not a quaternion"):
        quat_to_matrix(np.array([[1.0, 0, 0, 0], [0, 0, 0, 0]]))
    with pytest.raises(ValueError, match="4 components"):
        quat_to_matrix(np.ones(3))
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\)"):
        quat_to_matrix(np.ones((2, 3)))
    np.testing.assert_array_equal(OPTICAL_TO_MUJOCO_CAMERA @ OPTICAL_TO_MUJOCO_CAMERA, np.eye(3))


def test_plain_json_forms() -> None:
    value = {"b": (1, np.float64(2.5)), "a": np.arange(3), 3: {"z": np.int64(4), "y": math.nan}}
    canon = jsonio.plain(value, sort_keys=True)
    assert list(canon) == ["3", "a", "b"] and list(canon["3"]) == ["y", "z"]
    assert canon["a"] == [0, 1, 2] and canon["b"] == [1, 2.5] and canon["3"]["z"] == 4
    assert type(canon["3"]["z"]) is int and math.isnan(canon["3"]["y"])
    stored = jsonio.plain(value, nonfinite_to_none=True)
    assert list(stored) == ["b", "a", "3"] and stored["3"]["y"] is None
    json.dumps(stored, allow_nan=False)


def test_dumps_and_default() -> None:
    @dataclasses.dataclass
    class P:
        x: float

    assert json.loads(jsonio.dumps({"p": P(1.0), "a": np.ones(2), "s": np.float32(0.5)})) == {
        "p": {"x": 1.0},
        "a": [1.0, 1.0],
        "s": 0.5,
    }
    with pytest.raises(ValueError):
        jsonio.dumps({"x": math.inf})
    with pytest.raises(TypeError, match="not JSON serialisable: set"):
        jsonio.dumps({"x": {1}})
