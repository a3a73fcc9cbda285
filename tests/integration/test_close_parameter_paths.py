"""The parameter that decides the close — the closing threshold, and the controller preset it
belongs to — reaches the controller unchanged on every path into the pipeline: ``catch``,
``run`` in simulation and live, ``campaign`` (its ``[episode]`` table) and the Gymnasium
environment. Each path is stopped the moment the controller is built (the value it was given is
all that is checked), so no episode runs."""

from __future__ import annotations

import dataclasses

import pytest

from quadcatch.catching import assembly
from quadcatch.catching.controller import CatchController
from quadcatch.catching.presets import controller_config
from quadcatch.cli.main import main

pytestmark = pytest.mark.integration

VALUE = 0.0437  # no preset has it


class _Built(BaseException):
    def __init__(self, cfg: object) -> None:
        super().__init__()
        self.cfg = cfg


class _Caught(CatchController):
    def __init__(self, cfg, *args, **kwargs):
        raise _Built(cfg)


@pytest.fixture
def built(monkeypatch):
    monkeypatch.setattr(assembly, "CatchController", _Caught)


def _cfg_of(fn) -> object:
    with pytest.raises(_Built) as exc:
        fn()
    return exc.value.cfg


def _preset(name: str, t_thresh_s: float = VALUE) -> object:
    """The named preset's config with the threshold given."""
    return dataclasses.replace(controller_config(name), t_thresh_s=t_thresh_s)


def test_catch(built):
    cfg = _cfg_of(lambda: main(["catch", "--t-thresh", str(VALUE), "--controller", "catch"]))
    assert cfg == _preset("catch")


def test_run_in_simulation(built):
    argv = ["run", "--camera", "sim", "--robot", "sim", "--controller", "paper",
            "--t-thresh", str(VALUE)]  # fmt: skip
    cfg = _cfg_of(lambda: main(argv))
    assert cfg == _preset("paper")


def test_run_live_uses_the_chosen_controller(monkeypatch, tmp_path):
    """``run --camera realsense``: the live session gets the same settings — before, it always
    built the default controller whatever ``--controller`` said (run had no such option)."""
    from quadcatch.hardware import session

    seen = {}

    def fake_run_session(s, **kw):
        seen["session"] = s
        return {"type": "summary"}

    monkeypatch.setattr(session, "run_session", fake_run_session)
    mount = tmp_path / "mount.toml"
    mount.write_text("[mount]\ntilt_deg = 10.0\nposition_C_m = [0.25, 0.0, 0.05]\n")
    argv = ["run", "--camera", "realsense", "--robot", "none", "--calibration", str(mount),
            "--controller", "catch", "--t-thresh", str(VALUE)]  # fmt: skip
    assert main(argv) == 0
    assert seen["session"].catch.controller_config == _preset("catch")
    # without --t-thresh: the chosen controller's own threshold, as in simulation
    assert main(argv[:-2]) == 0
    assert seen["session"].catch.controller_config == controller_config("catch")


def test_campaign(built, tmp_path):
    toml = tmp_path / "c.toml"
    toml.write_text(f'[episode]\nt_thresh_s = {VALUE}\ncontroller = "squeeze"\n')
    argv = ["campaign", "--methods", "gmm", "--throws", "1", "--perception", "oracle",
            "--config", str(toml), "--out", str(tmp_path / "out"), "--no-progress"]  # fmt: skip
    cfg = _cfg_of(lambda: main(argv))
    assert cfg == _preset("squeeze")


def test_the_gymnasium_env(built):
    from quadcatch.envs.catch_env import CatchEnv

    env = CatchEnv(object_name="D", t_thresh_s=VALUE, controller="paper")
    cfg = _cfg_of(lambda: env.reset(seed=0))
    assert cfg == _preset("paper") == env.controller_config
