"""The compiled gravity kernel (:mod:`quadcatch.robot.kinematics_kernels`) against the reference
kinematics: the same torques to rounding; the compiled law refused by name where numba is
missing; the leg tables."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ConfigError
from quadcatch.robot import kinematics_kernels
from quadcatch.robot.kinematics import gravity_torques, leg_table, link_tables

angle = st.floats(-2.5, 2.5)
accel = st.floats(-30.0, 30.0)


@given(st.lists(angle, min_size=6, max_size=6), st.lists(accel, min_size=3, max_size=3))
@settings(max_examples=200, deadline=None)
def test_the_compiled_gravity_torques_are_the_references_to_rounding(q, g):
    q6, g3 = np.array(q), np.array(g)
    ref = gravity_torques(("FR", "FL"), (q[0:3], q[3:6]), g3).reshape(6)
    got = np.empty(6)
    kinematics_kernels.front_gravity(q6, g3, *link_tables(("FR", "FL")), got)
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-12)


def test_the_link_tables_are_the_constants_of_both_legs():
    hips, vecs, masses = link_tables(("FR", "FL"))
    assert hips.shape == (2, 3) and vecs.shape == (2, 5, 3) and masses.shape == (2, 3)
    assert hips[0, 1] < 0.0 < hips[1, 1]  # FR on the right, FL on the left
    assert np.all(masses > 0.0)
    with pytest.raises(ValueError, match="unknown leg"):
        link_tables(("XX",))
    table = leg_table(("FR", "FL"))
    np.testing.assert_array_equal(table[:, :3], hips)
    assert table[0, 3] < 0.0 < table[1, 3]  # the thigh joints' lateral offsets, outward


def test_without_numba_the_compiled_law_is_refused_by_name(monkeypatch):
    from quadcatch.catching.controller import compiled_law

    monkeypatch.setitem(sys.modules, "quadcatch.catching.controller.law_kernels", None)
    monkeypatch.delattr("quadcatch.catching.controller.law_kernels", raising=False)
    with pytest.raises(ConfigError, match="numba"):
        compiled_law._kernels()
