"""The hardware path never needs the simulator: ``quadcatch run --camera realsense --robot go1``
runs with ``import quadcatch.sim`` made to fail (a user with a real Go1 and no MuJoCo scene), and
loads no MuJoCo at all."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

HERE = Path(__file__).resolve().parent

SCRIPT = textwrap.dedent(
    """
    import importlib.abc, json, sys
    import numpy as np

    class BlockSim(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "quadcatch.sim" or name.startswith("quadcatch.sim."):
                raise ImportError(f"{name} is blocked in this test")
            return None

    sys.meta_path.insert(0, BlockSim())
    sys.path.insert(0, sys.argv[1])
    import fake_robot_interface as fake
    sys.modules["robot_interface"] = fake  # the SDK binding's stand-in
    from scipy.spatial.transform import Rotation

    from quadcatch.hardware import go1_lowlevel, realsense
    from quadcatch.robot.rig import load_rig

    rig = load_rig()
    R = rig.catch_frame.T_world_trunk[:3, :3]
    x, y, z, w = Rotation.from_matrix(R).as_quat()

    class KneelingPlant:
        # a Go1 resting in the rig's kneel: what its encoders and IMU report
        def apply(self, cmd):
            pass

        def read(self, low):
            hold = rig.kneel_hold_command()
            for j, i in enumerate(go1_lowlevel.SDK_MOTOR_INDEX):
                ms = low.motorState[int(i)]
                ms.q, ms.dq, ms.tauEst = rig.settled_q_rad[j], 0.0, hold.tau_ff_nm[j]
            low.imu.quaternion = [w, x, y, z]
            low.imu.gyroscope = [0.0, 0.0, 0.0]
            low.imu.accelerometer = list(R.T @ np.array([0.0, 0.0, 9.81]))
            low.tick += 1

    fake.UDP.plant = KneelingPlant()

    class NoFrames:
        # a connected camera that delivers nothing in this short run
        depth_scale_m = 0.001
        def poll(self):
            return []
        def stop(self):
            pass

    realsense.PipelineSource = lambda cfg: NoFrames()
    from quadcatch.cli.main import main

    rc = main(sys.argv[2:])
    loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("quadcatch", "mujoco"))
    print(json.dumps({"rc": rc, "modules": loaded}))
    """
)


def dry_run_with_the_simulator_blocked(tmp_path: Path, *extra: str) -> tuple[dict, dict]:
    """``quadcatch run --robot go1 --dry-run … --json`` in a fresh interpreter with the simulator
    blocked; returns its summary line and the module report."""
    cal = tmp_path / "cal.toml"
    cal.write_text("[mount]\ntilt_deg = 10.0\nposition_C_m = [0.05, 0.0, 0.3]\n")
    argv = ["run", "--camera", "realsense", "--robot", "go1", "--dry-run", "--calibration",
            str(cal), "--duration", "0.2", "--json", *extra]  # fmt: skip
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(HERE), *argv],
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [json.loads(s) for s in proc.stdout.splitlines() if s.startswith("{")]
    summary, report = lines[-2], lines[-1]
    assert report["rc"] == 0, proc.stderr[-3000:]
    return summary, report


def test_run_robot_go1_works_with_the_simulator_blocked(tmp_path: Path) -> None:
    summary, report = dry_run_with_the_simulator_blocked(tmp_path)
    assert summary["type"] == "summary" and summary["robot"] == "go1" and summary["dry_run"]
    assert not any(m.startswith("quadcatch.sim") for m in report["modules"])
    assert "quadcatch.catching.assembly" in report["modules"]
    assert "mujoco" not in report["modules"]  # not even MuJoCo itself is loaded
