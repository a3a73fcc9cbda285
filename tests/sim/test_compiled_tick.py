"""The compiled physics tick against the Python reference: the same bits, the path recorded,
the reference where the compiled one cannot run."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.robot.interface import JointCommand
from quadcatch.sim import compiled_tick
from quadcatch.sim.actuator import ActuatorConfig
from quadcatch.sim.episode import run_episode
from quadcatch.sim.episode_config import EpisodeConfig
from quadcatch.sim.episode_result import behaviour
from quadcatch.sim.episode_world import physics_identity
from quadcatch.sim.world import World, WorldConfig


def _run(path: str, actuator: ActuatorConfig, ticks: int = 300, resets: int = 2) -> str:
    """SHA-256 of the joint state and the motor torques over ``ticks`` ticks (five 0.2 ms physics
    steps each, the episodes' step) of commands that
    change every 7 ticks, with ``resets`` resets in between (the actuator's reset rewrites its
    active command in place)."""
    w = World(WorldConfig(sim_dt_s=0.0002, tick_path=path, actuator=actuator, seed=0))
    assert w.tick_path == path  # the path asked for is the one that runs
    rng = np.random.default_rng(3)
    hold = w.kneel_hold_command()
    h = hashlib.sha256()
    for _ in range(resets):
        w.reset()
        cmd = hold
        for k in range(ticks):
            if k % 7 == 0:
                q = hold.q_des_rad + rng.normal(0.0, 0.05, 12)
                cmd = dataclasses.replace(hold, q_des_rad=q)
            w.actuator.send(cmd)
            w.step_control()
            for a in (w.data.qpos, w.data.qvel, w.actuator.applied_nm, w.data.ctrl):
                h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize(
    "actuator",
    [
        ActuatorConfig(),  # the default: 2 ms delay (a whole number of ticks), 3 ms lag
        ActuatorConfig(delay_s=0.0006, lag_tau_s=0.003),  # the command switches mid-tick
        ActuatorConfig(delay_s=0.0, lag_tau_s=0.0),  # an ideal torque source
        ActuatorConfig(torque_scale=0.5),  # clamped often
    ],
    ids=["default", "mid-tick", "ideal", "derated"],
)
def test_the_compiled_tick_gives_the_references_bits(actuator: ActuatorConfig) -> None:
    # numba is a runtime dependency: the compiled tick must be there to be compared
    assert compiled_tick.available()
    assert _run("compiled", actuator) == _run("reference", actuator)


def test_a_world_says_which_path_it_runs() -> None:
    assert World(WorldConfig(tick_path="compiled")).tick_path == "compiled"
    assert World(WorldConfig(tick_path="reference")).tick_path == "reference"


def test_a_world_compiles_its_tick_when_built_not_in_its_first_tick() -> None:
    from quadcatch.sim import tick_kernel

    w = World(WorldConfig(tick_path="compiled"))
    built = tick_kernel.run_kernel.signatures
    assert built  # compiled (or loaded from the cache) by the constructor
    ref = World(WorldConfig(tick_path="reference"))  # not warmed up
    for a, b in [
        (w.data.qpos, ref.data.qpos),
        (w.data.qvel, ref.data.qvel),
        (w.data.ctrl, ref.data.ctrl),
        (w.actuator.applied_nm, ref.actuator.applied_nm),
    ]:
        assert a.tobytes() == b.tobytes()  # the warm-up stepped and wrote nothing
    assert w.data.time == ref.data.time == 0.0
    w.actuator.send(w.kneel_hold_command())
    w.step_control()
    assert tick_kernel.run_kernel.signatures == built  # the tick ran what was built


def test_the_reference_runs_where_the_compiled_tick_cannot(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled_tick, "_kernel", lambda: None)
    assert not compiled_tick.available()
    assert compiled_tick.resolve_tick_path("compiled") == "reference"
    assert World(WorldConfig(tick_path="compiled")).tick_path == "reference"
    with pytest.raises(RuntimeError, match="not available"):
        w = World()
        compiled_tick.run_substeps(w.model, w.data, 1, (w.data.qpos,) * 3, (np.zeros((1, 5, 12)),
                                   np.zeros(1, dtype=np.int64)), (w.data.ctrl,) * 2,
                                   np.zeros(12), 1.0)  # fmt: skip


def test_an_unknown_tick_path_is_refused() -> None:
    with pytest.raises(ConfigError, match="tick_path"):
        WorldConfig(tick_path="fast")
    with pytest.raises(ConfigError, match="tick_path"):
        compiled_tick.resolve_tick_path("fast")


def test_the_path_enters_the_campaign_id_and_the_record() -> None:
    ref = physics_identity(EpisodeConfig(tick_path="reference"))
    assert ref["tick_path"] == "reference"
    assert physics_identity(EpisodeConfig())["tick_path"] == compiled_tick.resolve_tick_path(
        "compiled"
    )
    r = run_episode(EpisodeConfig(tick_path="reference"), seed=0)
    assert r.extra["tick_path"] == "reference"
    # ... and what two paths must agree on leaves it (and the timings) out
    kept = behaviour(r.to_dict())
    assert "timings" not in kept and "tick_path" not in kept["extra"]
    assert kept["extra"]["contact"] == r.to_dict()["extra"]["contact"]


def test_the_schedule_hands_over_each_command_at_its_step() -> None:
    """The delay line resolved for a tick: the command active at each physics step, as (cmds,
    starts), and the step counter advanced as ``n`` single steps would."""
    from quadcatch.sim.actuator import ActuatorModel

    act = ActuatorModel(ActuatorConfig(delay_s=0.0006), sim_dt_s=0.0002)  # 3 steps
    a = JointCommand.pd(np.zeros(12), 10.0, 1.0)
    b = JointCommand.pd(np.ones(12), 10.0, 1.0)
    act.send(a)
    cmds, starts = act.schedule(5)
    assert starts.tolist() == [0, 3] and cmds[1][0].tolist() == [0.0] * 12
    assert np.all(cmds[0] == 0.0)  # nothing was active before: zero command
    act.send(b)
    cmds, starts = act.schedule(5)  # b was sent at step 5: active from step 8 = index 3
    assert starts.tolist() == [0, 3] and np.all(cmds[1][0] == 1.0)
    cmds, starts = act.schedule(5)
    assert starts.tolist() == [0] and np.all(cmds[0][0] == 1.0)
