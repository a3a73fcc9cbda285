"""The shipped stand-up artifact: it loads, it satisfies the transcription's constraints, it
interpolates linearly to 1 ms, and a corrupt or mismatched artifact fails with a clear error."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ArtifactError, ConfigError
from quadcatch.robot import go1_constants as g1
from quadcatch.standup import planar_model as pm
from quadcatch.standup.artifact import (
    FORMAT_VERSION,
    default_artifact_path,
    interpolate,
    load_artifact,
    save_artifact,
)
from quadcatch.standup.optimize import PHASE_ALL_FEET, PHASE_KNEEL, PHASE_REAR_FEET

ART = load_artifact()
TRAJ = ART.trajectory
CFG = TRAJ.config
MODEL = pm.PlanarModel(pm.PlanarParams.from_constants(foot_sink_m=CFG.foot_sink_m or 0.0))


def test_shipped_artifact_is_small_and_solved() -> None:
    npz = default_artifact_path()
    assert npz.stat().st_size + npz.with_suffix(".json").stat().st_size < 100_000
    rep = TRAJ.report
    assert rep.success and rep.status == "Solve_Succeeded"
    assert rep.max_constraint_violation < 1e-5
    assert ART.metadata["constants_hash"] == pm.constants_hash()
    assert ART.metadata["format_version"] == FORMAT_VERSION
    assert np.allclose(np.diff(TRAJ.t_s), CFG.dt_s)


def test_initial_and_final_configurations() -> None:
    q0 = MODEL.home_pose()
    np.testing.assert_allclose(TRAJ.q[0], q0, atol=1e-6)
    np.testing.assert_allclose(TRAJ.v[0], 0.0, atol=1e-6)
    kneel = g1.KNEEL_LEG_Q_RAD
    np.testing.assert_allclose(
        TRAJ.q[-1, 3:], [kneel["FR"][1], kneel["FR"][2], kneel["RR"][1], kneel["RR"][2]], atol=1e-6
    )
    np.testing.assert_allclose(TRAJ.v[-1], 0.0, atol=1e-6)
    for name in ("rear_foot", "rear_knee"):
        assert MODEL.contact_point(name, TRAJ.q[-1])[1] == pytest.approx(0.0, abs=1e-6)


def test_dynamics_residuals_are_small() -> None:
    """M(q_k)(v_{k+1} − v_k) = h (Sτ_k + τ_f − C v − g + Σ Jᵀ f) and q_{k+1} = q_k + h v_{k+1}."""
    h = CFG.dt_s
    worst = 0.0
    for k in range(len(TRAJ.t_s) - 1):
        q, v = TRAJ.q[k], TRAJ.v[k]
        gen = (
            MODEL.S @ TRAJ.tau_nm[k]
            + np.asarray(MODEL.tau_f(v)).ravel()
            - MODEL.bias_forces(q, v)
            + MODEL.contact_jacobian("rear_foot", q).T @ TRAJ.f_rear_n[k]
            + MODEL.contact_jacobian("front_foot", q).T @ TRAJ.f_front_n[k]
            + MODEL.contact_jacobian("rear_knee", q).T @ TRAJ.f_knee_n[k]
        )
        res = MODEL.mass_matrix(q) @ (TRAJ.v[k + 1] - v) - h * gen
        worst = max(worst, float(np.max(np.abs(res))))
        np.testing.assert_allclose(TRAJ.q[k + 1], q + h * TRAJ.v[k + 1], atol=1e-6)
    # float32 forces in the file: allow their rounding (|f| ≤ ~500 N → 3e-5 N) times h.
    assert worst < 1e-4


def test_contacts_phases_and_limits() -> None:
    p_rear0 = MODEL.contact_point("rear_foot", TRAJ.q[0])
    p_front0 = MODEL.contact_point("front_foot", TRAJ.q[0])
    mu, fmin = CFG.friction_mu, CFG.min_normal_force_n
    lo, hi = MODEL.joint_ranges()
    tau_max = MODEL.torque_limits() * CFG.torque_fraction
    for k, ph in enumerate(TRAJ.phase):
        q = TRAJ.q[k]
        np.testing.assert_allclose(MODEL.contact_point("rear_foot", q), p_rear0, atol=1e-6)
        active = {"rear": TRAJ.f_rear_n[k]}
        if ph == PHASE_ALL_FEET:
            np.testing.assert_allclose(MODEL.contact_point("front_foot", q), p_front0, atol=1e-6)
            active["front"] = TRAJ.f_front_n[k]
        else:
            assert np.all(TRAJ.f_front_n[k] == 0)
        if ph == PHASE_KNEEL:
            assert MODEL.contact_point("rear_knee", q)[1] == pytest.approx(0.0, abs=1e-6)
            active["knee"] = TRAJ.f_knee_n[k]
        else:
            assert MODEL.contact_point("rear_knee", q)[1] >= -1e-6
        if ph == PHASE_REAR_FEET and k > np.argmax(TRAJ.phase == PHASE_REAR_FEET):
            assert MODEL.contact_point("front_foot", q)[1] > p_front0[1]
        for f in active.values():
            assert f[1] >= fmin - 1e-4
            assert abs(f[0]) <= mu * f[1] + 1e-4
        assert np.all(q[3:] >= lo - 1e-6) and np.all(q[3:] <= hi + 1e-6)
        assert np.all(np.abs(TRAJ.v[k, 3:]) <= MODEL.velocity_limits() + 1e-6)
        assert np.all(np.abs(TRAJ.tau_nm[k]) <= tau_max + 1e-6)
    assert {PHASE_ALL_FEET, PHASE_REAR_FEET, PHASE_KNEEL} == set(TRAJ.phase.tolist())


def test_interpolation_reproduces_nodes_and_is_linear() -> None:
    dense = interpolate(TRAJ, 0.001)
    step = round(CFG.dt_s / 0.001)
    np.testing.assert_allclose(dense.q[::step], TRAJ.q, atol=1e-12)
    np.testing.assert_allclose(dense.tau_nm[::step], TRAJ.tau_nm, atol=1e-12)
    mid = dense.q[step // 2 :: step][: len(TRAJ.t_s) - 1]
    np.testing.assert_allclose(mid, 0.5 * (TRAJ.q[:-1] + TRAJ.q[1:]), atol=1e-12)
    assert dense.t_s[-1] == pytest.approx(TRAJ.t_s[-1])


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0))
def test_interpolated_value_lies_on_the_segment(frac: float) -> None:
    dense = interpolate(TRAJ, 0.001)
    i = round(frac * (len(dense.t_s) - 1))
    k = min(i // 10, len(TRAJ.t_s) - 2)
    s = (dense.t_s[i] - TRAJ.t_s[k]) / CFG.dt_s
    np.testing.assert_allclose(dense.v[i], (1 - s) * TRAJ.v[k] + s * TRAJ.v[k + 1], atol=1e-9)


def test_interpolation_rejects_a_step_that_does_not_divide_the_grid() -> None:
    with pytest.raises(ConfigError, match="divide"):
        interpolate(TRAJ, 0.003)
    with pytest.raises(ConfigError):
        interpolate(TRAJ, 0.0)


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    src = default_artifact_path()
    dst = tmp_path / "a.npz"
    shutil.copy(src, dst)
    shutil.copy(src.with_suffix(".json"), dst.with_suffix(".json"))
    return dst


def test_round_trip(tmp_path: Path) -> None:
    p = save_artifact(TRAJ, tmp_path / "x")
    back = load_artifact(p).trajectory
    np.testing.assert_array_equal(back.q, TRAJ.q)
    assert back.config == CFG
    assert back.report == TRAJ.report


def test_truncated_npz_is_refused(copy: Path) -> None:
    copy.write_bytes(copy.read_bytes()[:500])
    with pytest.raises(ArtifactError, match="checksum"):
        load_artifact(copy)


def test_broken_json_is_refused(copy: Path) -> None:
    copy.with_suffix(".json").write_text("{not json")
    with pytest.raises(ArtifactError, match="not valid JSON"):
        load_artifact(copy)


def test_missing_file_is_refused(copy: Path) -> None:
    copy.with_suffix(".json").unlink()
    with pytest.raises(ArtifactError, match="missing"):
        load_artifact(copy)


def test_other_format_version_is_refused(copy: Path) -> None:
    meta = json.loads(copy.with_suffix(".json").read_text())
    meta["format_version"] = FORMAT_VERSION + 1
    copy.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ArtifactError, match="format_version"):
        load_artifact(copy)


def test_artifact_for_other_constants_is_refused(copy: Path, monkeypatch) -> None:
    """Changing a keyframe number in go1_constants invalidates the artifact, and the error
    names the differing constant and the fix."""
    monkeypatch.setattr(g1, "KNEEL_TRUNK_POS_M", (0.0, 0.0, 0.41))
    with pytest.raises(ArtifactError) as exc:
        load_artifact(copy)
    assert "kneel_trunk_pos_m" in str(exc.value)
    assert "--optimize" in str(exc.value)
    load_artifact(copy, check_constants=False)  # explicitly allowed


def test_tampered_arrays_with_a_fresh_checksum_are_refused(copy: Path) -> None:
    import hashlib
    import io

    with np.load(copy) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["q"] = arrays["q"][:, :5]
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    copy.write_bytes(buf.getvalue())
    meta = json.loads(copy.with_suffix(".json").read_text())
    meta["npz_sha256"] = hashlib.sha256(buf.getvalue()).hexdigest()
    copy.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ArtifactError, match="shape"):
        load_artifact(copy)
