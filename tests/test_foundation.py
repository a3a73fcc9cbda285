"""The shared foundation: conventions, errors, configs, the Go1 constants, the interfaces."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from quadcatch import conventions as cv
from quadcatch.config import from_mapping, load_toml, require_positive
from quadcatch.errors import ConfigError, DataError, InputError, InvalidMeasurement, QuadcatchError
from quadcatch.perception.measurement import Measurement
from quadcatch.robot import go1_constants as g
from quadcatch.robot.interface import JointCommand


def test_total_mass_is_the_menageries() -> None:
    assert g.TOTAL_MASS_KG == pytest.approx(12.743448, abs=1e-6)


def test_mirroring_rules_match_parameters_sheet() -> None:
    # hip COM x flips on rear legs, y on left legs; thigh COM y flips on left legs [M]
    fr, fl, rr, rl = (g.hip_inertial(leg) for leg in g.LEGS)
    assert fr.com_m[0] == -rr.com_m[0] and fr.com_m[1] == -fl.com_m[1]
    assert rl.com_m[0] == fl.com_m[0] * -1 and rl.com_m[1] == rr.com_m[1] * -1
    # full tensors: left negates Ixy, Iyz; rear negates Ixy, Ixz (sheet §5)
    assert fl.inertia[3] == -fr.inertia[3] and fl.inertia[5] == -fr.inertia[5]
    assert rr.inertia[3] == -fr.inertia[3] and rr.inertia[4] == -fr.inertia[4]
    assert g.thigh_inertial("FL").com_m[1] == -g.thigh_inertial("FR").com_m[1]
    for leg in g.LEGS:
        for inertial in (g.hip_inertial(leg), g.thigh_inertial(leg), g.calf_inertial(leg)):
            assert np.all(np.linalg.eigvalsh(inertial.matrix()) > 0)


def test_joint_tables_expand_in_sdk_order() -> None:
    assert g.JOINT_NAMES[:3] == ("FR_hip_joint", "FR_thigh_joint", "FR_calf_joint")
    assert g.TORQUE_LIMITS_NM.tolist() == [23.7, 23.7, 35.55] * 4
    assert g.joint_index("RL", "calf") == 11
    assert np.all(g.JOINT_LOWER_RAD < g.kneel_q()) and np.all(g.kneel_q() < g.JOINT_UPPER_RAD)
    assert np.all(g.JOINT_LOWER_RAD < g.home_q()) and np.all(g.home_q() < g.JOINT_UPPER_RAD)


def test_contract_defaults() -> None:
    assert cv.X_OFFSET_M == 0.25 and cv.Y_OPENED_M == 0.15 and cv.Y_CLOSED_M == 0.01
    assert (cv.CONTROL_DT_S / cv.SIM_DT_S) == pytest.approx(round(cv.CONTROL_DT_S / cv.SIM_DT_S))
    assert cv.OBJECTS["D"].test_only and not any(
        cv.OBJECTS[k].test_only for k in cv.TRAINING_OBJECTS
    )
    assert all(0.15 <= o.mass_kg <= 0.20 for o in cv.OBJECTS.values())


def test_error_hierarchy() -> None:
    assert issubclass(ConfigError, InputError) and issubclass(InputError, QuadcatchError)
    err = DataError("bad row", path="track.csv", line=7)
    assert str(err).startswith("track.csv:7: ") and err.line == 7
    assert InvalidMeasurement("no_depth", "depth is 0").reason == "no_depth"


@dataclass(frozen=True)
class _Cfg:
    gain: float = 1.0
    n: int = 3
    name: str = "x"
    pair: tuple[float, float] = (0.0, 1.0)

    def __post_init__(self) -> None:
        require_positive("gain", self.gain)


def test_from_mapping_validates_and_names_keys() -> None:
    cfg = from_mapping(_Cfg, {"gain": 2, "pair": [1, 2]})
    assert cfg == _Cfg(gain=2.0, pair=(1.0, 2.0))
    with pytest.raises(ConfigError, match="unknown key.*gian.*valid keys: gain"):
        from_mapping(_Cfg, {"gian": 2})
    with pytest.raises(ConfigError, match="n: expected an integer"):
        from_mapping(_Cfg, {"n": 2.5})
    with pytest.raises(ConfigError, match="gain must be a finite number > 0"):
        from_mapping(_Cfg, {"gain": -1})
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.gain = 3.0  # type: ignore[misc]


def test_load_toml_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("a = = 1\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(bad)
    with pytest.raises(ConfigError, match="cannot be read"):
        load_toml(tmp_path / ("x" * 300 + ".toml"))  # too long a name, even to look it up


def test_measurement_validation() -> None:
    m = Measurement(1.0, 1.07, p_C_m=np.array([1.0, 0.0, 0.2]), cov_C_m2=np.eye(3) * 1e-4)
    assert m.ok
    r = Measurement.rejected(1.0, 1.07, "no_depth")
    assert not r.ok and r.p_C_m is None
    with pytest.raises(ValueError, match="precedes"):
        Measurement(1.0, 0.9, p_C_m=np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        Measurement(1.0, 1.0, p_C_m=np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="needs p_C_m"):
        Measurement(1.0, 1.0)


@given(
    st.lists(st.floats(-3, 3), min_size=12, max_size=12),
    st.lists(st.floats(-30, 30), min_size=12, max_size=12),
    st.floats(0, 200),
    st.floats(0, 10),
)
def test_joint_command_torque_matches_sdk_law(
    q: list[float], dq: list[float], kp: float, kd: float
) -> None:
    q_des = np.asarray(g.kneel_q())
    cmd = JointCommand.pd(q_des, kp, kd, tau_ff_nm=np.ones(12))
    expected = kp * (q_des - np.asarray(q)) + kd * (0 - np.asarray(dq)) + 1.0
    np.testing.assert_allclose(cmd.torque_at(np.asarray(q), np.asarray(dq)), expected)


def test_joint_command_rejects_bad_shapes_and_gains() -> None:
    with pytest.raises(ValueError, match=r"shape \(12,\)"):
        JointCommand.torque(np.zeros(11))
    with pytest.raises(ValueError, match="non-negative"):
        JointCommand.pd(np.zeros(12), -1.0, 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        JointCommand.torque(np.full(12, np.inf))
