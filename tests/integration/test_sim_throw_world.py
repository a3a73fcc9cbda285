"""Throws in the full world (robot kneeling, scene, onboard camera): arrivals scatter as the
CONTRACT says, videos are written, rendered throws are deterministic."""

from __future__ import annotations

import dataclasses
import json

import imageio.v2 as imageio
import numpy as np
import pytest

from quadcatch.cli.main import main
from quadcatch.conventions import AIM_SCATTER_SIGMA_M, X_OFFSET_M
from quadcatch.sim.throw_run import ThrowRunConfig, run_throw
from quadcatch.sim.thrower import ThrowConfig

pytestmark = pytest.mark.integration


def test_arrivals_scatter_by_the_aim_sigma_around_the_aim():
    aim = "0.25,0.0,0.0"  # on the catch plane, so arrival_point and aim are comparable
    errs = []
    for seed in range(24):
        r = run_throw(ThrowRunConfig(aim=aim, seed=seed, after_arrival_s=0.0))
        assert r.arrival_point is not None
        # the world's arrival is the contact-free flight model's prediction, up to a graze of a
        # foot by a box edge before its centre reaches the plane
        assert np.linalg.norm(r.arrival_point - r.plan["predicted_arrival_C"]) < 5e-3
        errs.append(r.arrival_point[1:] - np.array([0.0, 0.0]))
    e = np.array(errs)
    sd = e.std(axis=0, ddof=1)
    # target scatter σ per axis; the flight-time difference between target and plane adds little
    assert np.all(sd > 0.5 * AIM_SCATTER_SIGMA_M) and np.all(sd < 1.6 * AIM_SCATTER_SIGMA_M)
    assert np.all(np.abs(e.mean(axis=0)) < 3 * 1.6 * AIM_SCATTER_SIGMA_M / np.sqrt(len(e)))


def test_drag_and_scatter_off_lands_exactly_for_every_object():
    for obj in "ABCD":
        cfg = ThrowRunConfig(
            throw=ThrowConfig(object=obj).exact(), aim="0.25,-0.02,0.1", after_arrival_s=0.0
        )
        r = run_throw(cfg)
        np.testing.assert_allclose(r.arrival_point, [X_OFFSET_M, -0.02, 0.1], atol=1e-6)
        vac = run_throw(dataclasses.replace(cfg, throw=dataclasses.replace(cfg.throw, drag=False)))
        np.testing.assert_allclose(vac.arrival_point, [X_OFFSET_M, -0.02, 0.1], atol=1e-6)
        # the same target needs a harder throw in air
        assert np.linalg.norm(r.plan["release_vel_C"]) > np.linalg.norm(vac.plan["release_vel_C"])


def test_videos_and_rendered_determinism(tmp_path, capsys):
    ext, onb = tmp_path / "ext.mp4", tmp_path / "onb.mp4"
    rc = main(
        [
            "sim",
            "throw",
            "--seed",
            "2",
            "--resolution",
            "424x240",
            "--tilt",
            "0",
            "--after",
            "0.1",
            "--video",
            str(ext),
            "--onboard-video",
            str(onb),
            "--json",
        ]
    )
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    shapes = [f.shape for f in imageio.get_reader(str(onb))]  # (its len() is inf: no list())
    assert len(shapes) == d["frames"] and shapes[0] == (240, 2 * 424, 3)
    assert sum(1 for _ in imageio.get_reader(str(ext))) == d["frames"]
    # rendering changes nothing about the throw: the same seed without rendering is identical
    plain = run_throw(ThrowRunConfig(seed=2, after_arrival_s=0.1))
    assert plain.plan["release_vel_C"] == d["release_vel_C"]
    assert plain.arrival_point.tolist() == d["arrival_point"]
