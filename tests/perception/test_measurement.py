"""The measurement's JSON codec (perception/measurement.py): exact floats both ways, rejections
and the measured width kept, a log written before the width was measured still read."""

from __future__ import annotations

import json

import numpy as np

from quadcatch.perception.measurement import Measurement, measurement_dict, measurement_from_dict


def test_measurement_dict_round_trip():
    m = Measurement(0.1, 0.2, p_C_m=np.array([1.0, 2.0, 3.0]), cov_C_m2=np.eye(3) * 1e-4,
                    source="oracle", pixel_uv=(1.5, 2.5))  # fmt: skip
    back = measurement_from_dict(json.loads(json.dumps(measurement_dict(m))))
    assert np.array_equal(back.p_C_m, m.p_C_m) and np.array_equal(back.cov_C_m2, m.cov_C_m2)
    r = measurement_from_dict(measurement_dict(Measurement.rejected(0.1, 0.2, "no_depth")))
    assert r.reason == "no_depth" and r.p_C_m is None


def test_the_width_survives_the_log_round_trip():
    m = Measurement(0.1, 0.2, p_C_m=np.array([1.0, 0.0, 0.2]), source="x", half_width_m=0.035)
    assert measurement_from_dict(measurement_dict(m)).half_width_m == 0.035
    d = measurement_dict(m)
    del d["half_width_m"]  # a log written before the width was measured
    assert measurement_from_dict(d).half_width_m is None
