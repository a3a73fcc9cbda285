"""The one assembly of the pipeline (catching/assembly.py) on the shipped rig: the settings'
controller and pipeline configs wired in, the estimator's predictor handed to a locator that
gates with one, and the episode-log header that stores the settings whole."""

from __future__ import annotations

import json

import numpy as np

from quadcatch.catching.assembly import build_pipeline, ground_z_C, log_header
from quadcatch.catching.settings import CatchSettings
from quadcatch.perception.camera import Intrinsics
from quadcatch.perception.measurement import Measurement
from quadcatch.robot.rig import load_rig

K = Intrinsics.from_hfov(640, 480, 90.0)


class NoCamera:
    intrinsics = K

    def frames_until(self, t_s: float) -> list:
        return []

    def close(self) -> None: ...


class GatingLocator:
    """A locator that crops around a predicted pixel (as the YOLO one does)."""

    name = "gating"
    processing_time_s = 0.0

    def __init__(self) -> None:
        self.predictor = None
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def locate(self, frame) -> Measurement:
        return Measurement.rejected(frame.t_capture_s, frame.t_available_s, "no_detection")


def test_the_settings_are_wired_in():
    rig = load_rig()
    s = CatchSettings(method="plane", controller="catch", t_thresh_s=0.05, processing_time_s=0.01)
    loc = GatingLocator()
    pipe = build_pipeline(s, rig, NoCamera(), loc)
    assert pipe.controller.cfg is s.controller_config and pipe.cfg is s.pipeline
    assert pipe.controller.cfg.t_thresh_s == 0.05 and pipe.processing_time_s == 0.01
    assert loc.predictor is pipe.estimator.predictor and loc.resets == 1
    assert pipe.estimator.throw_start.confirm_pairs == s.throw_start_confirm_pairs == 3


def test_the_header_stores_the_settings_whole():
    rig = load_rig()
    s = CatchSettings(method="gmm", controller="paper", t_thresh_s="published")
    h = json.loads(json.dumps(log_header(s, rig, seed=7, hardware={"robot": "none"})))
    assert CatchSettings.from_mapping(h["catch"]) == s and h["episode"] == h["catch"]
    assert h["controller"]["t_thresh_s"] == 0.15 and h["pipeline"]["method"] == "gmm"
    assert h["gmm"] is not None and h["seed"] == 7 and h["hardware"] == {"robot": "none"}
    assert h["ground_z_C_m"] == ground_z_C(rig) == -float(rig.T_world_C[2, 3])
    assert np.allclose(h["center_C_m"], rig.workspace.nominal_center_C)
    # a simulated episode passes its whole config as `episode`
    assert log_header(s, rig, seed=None, episode={"object_name": "D"})["episode"] == {
        "object_name": "D"
    }
