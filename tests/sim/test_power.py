"""The power models: mechanical Σ|τ q̇| and electrical = mechanical + Joule (CONTRACT "Power")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ConfigError
from quadcatch.sim.power import (
    MOTOR_HIGH_LOSS,
    MOTOR_LOW_LOSS,
    MotorConstants,
    electrical_power_w,
    joule_power_w,
    mechanical_power_w,
    summarize_power,
    window_mask,
)


def test_mechanical_power_closed_form():
    tau = np.zeros(12)
    dq = np.zeros(12)
    tau[0], dq[0] = 2.0, 3.0  # +6 W
    tau[5], dq[5] = -4.0, 0.5  # −2 W, counted as +2 (no regeneration credit)
    assert mechanical_power_w(tau, dq)[0] == pytest.approx(8.0)


def test_joule_power_closed_form():
    m = MotorConstants(
        kt_nm_a=0.1, phase_resistance_ohm=0.5, gear_hip=5.0, gear_thigh=5.0, gear_knee=10.0
    )
    tau = np.zeros(12)
    tau[0] = 1.0  # hip: I = 1 / (5 · 0.1) = 2 A → 0.5 · 4 = 2 W
    tau[2] = 3.0  # knee: I = 3 / (10 · 0.1) = 3 A → 0.5 · 9 = 4.5 W
    assert joule_power_w(tau, m)[0] == pytest.approx(6.5)
    assert electrical_power_w(tau, np.zeros(12), m)[0] == pytest.approx(6.5)


def test_default_motor_constants_use_the_assumed_gear_ratios():
    m = MotorConstants()
    assert m.gear_ratios()[0] == 6.33 and m.gear_ratios()[2] == 9.5
    with pytest.raises(ConfigError):
        MotorConstants(kt_nm_a=0.0)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-30, 30), min_size=12, max_size=12),
    st.lists(st.floats(-20, 20), min_size=12, max_size=12),
)
def test_electrical_bounds_mechanical_and_ranges_are_ordered(tau, dq):
    tau_a, dq_a = np.array(tau), np.array(dq)
    mech = mechanical_power_w(tau_a, dq_a)[0]
    lo = electrical_power_w(tau_a, dq_a, MOTOR_LOW_LOSS)[0]
    mid = electrical_power_w(tau_a, dq_a)[0]
    hi = electrical_power_w(tau_a, dq_a, MOTOR_HIGH_LOSS)[0]
    assert mech >= 0.0
    assert mech <= lo + 1e-9 <= mid + 2e-9 <= hi + 3e-9


def test_window_is_half_a_second_before_to_one_after_arrival():
    t = np.round(np.arange(0.0, 3.0, 0.001), 6)
    mask = window_mask(t, 1.0)
    assert t[mask][0] == pytest.approx(0.5) and t[mask][-1] == pytest.approx(2.0)


def test_summary_averages_only_inside_the_window():
    t = np.round(np.arange(0.0, 3.0, 0.001), 6)
    tau = np.zeros((t.size, 12))
    dq = np.zeros((t.size, 12))
    tau[:, 0], dq[:, 0] = 1.0, 1.0
    inside = window_mask(t, 1.2)
    tau[~inside, 0] = 100.0  # must not count
    s = summarize_power(t, tau, dq, 1.2)
    assert s.mean_power_mech_w == pytest.approx(1.0)
    assert s.elec_range_w[0] <= s.mean_power_elec_w <= s.elec_range_w[1]
    assert s.window_s == pytest.approx((0.7, 2.2))
    assert s.coverage == pytest.approx(1.0, abs=2e-3)
    short = summarize_power(t[:1500], tau[:1500], dq[:1500], 1.2)
    assert short.coverage == pytest.approx(0.8 / 1.5, abs=2e-3)


def test_summary_rejects_bad_input():
    t = np.arange(10) * 0.001
    with pytest.raises(ValueError, match="no sample"):
        summarize_power(t, np.zeros((10, 12)), np.zeros((10, 12)), 5.0)
    with pytest.raises(ValueError, match="columns"):
        mechanical_power_w(np.zeros((3, 11)), np.zeros((3, 11)))
    with pytest.raises(ValueError, match="same shape"):
        mechanical_power_w(np.zeros((3, 12)), np.zeros((2, 12)))
    with pytest.raises(ConfigError):
        summarize_power(t, np.zeros((10, 12)), np.zeros((10, 12)), math.nan)
