"""The hardware path never needs the simulator: ``quadcatch run --camera realsense --robot go1``
runs with ``import quadcatch.sim`` made to fail (a user with a real Go1 and no MuJoCo scene), and
loads no MuJoCo at all. The SDK binding is the real one; a small responder thread (our wire codec,
no simulator) stands for a Go1 resting in the kneel."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

HERE = Path(__file__).resolve().parent


def free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = int(s.getsockname()[1])
    s.close()
    return port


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
    import socket, threading, time
    from scipy.spatial.transform import Rotation

    from quadcatch.hardware import realsense
    from quadcatch.robot import go1_wire as wire
    from quadcatch.robot.rig import load_rig

    rig = load_rig()
    R = rig.catch_frame.T_world_trunk[:3, :3]
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    q = np.zeros(20)
    tau = np.zeros(20)
    q[wire.SDK_MOTOR_INDEX] = rig.settled_q_rad
    tau[wire.SDK_MOTOR_INDEX] = rig.kneel_hold_command().tau_ff_nm
    local_port = int(sys.argv[sys.argv.index("--go1-local-port") + 1])
    robot_port = int(sys.argv[sys.argv.index("--go1-port") + 1])

    def respond():
        # a Go1 resting in the rig's kneel: what its encoders and IMU report, every 1 ms; from
        # the robot's port (the SDK's socket is connected: it takes datagrams from there only)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", robot_port))
        for tick in range(1, 20000):
            state = wire.LowStatePacket(
                q_rad=q, tau_est_nm=tau, imu_quat_wxyz=np.array([w, x, y, z]),
                imu_acc_m_s2=R.T @ np.array([0.0, 0.0, 9.81]), tick=tick,
            )
            try:
                sock.sendto(wire.encode_low_state(state), ("127.0.0.1", local_port))
            except OSError:  # nobody listening yet: ICMP port unreachable
                pass
            time.sleep(0.001)

    threading.Thread(target=respond, daemon=True).start()

    class NoFrames:
        # a connected camera that delivers nothing in this short run
        depth_scale_m = 0.001
        ended = False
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
            str(cal), "--duration", "0.2", "--json", "--go1-ip", "127.0.0.1",
            "--go1-port", str(free_port()), "--go1-local-port", str(free_port()),
            *extra]  # fmt: skip
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(HERE), *argv],
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [json.loads(s) for s in proc.stdout.splitlines()]  # stdout: JSON only
    summary, report = lines[-2], lines[-1]
    assert report["rc"] == 0, proc.stderr[-3000:]
    return summary, report


def test_run_robot_go1_works_with_the_simulator_blocked(tmp_path: Path) -> None:
    summary, report = dry_run_with_the_simulator_blocked(tmp_path)
    assert summary["type"] == "summary" and summary["robot"] == "go1" and summary["dry_run"]
    assert summary["link"]["received"] > 20 and summary["link"]["sent"] == 0  # the real binding
    assert not any(m.startswith("quadcatch.sim") for m in report["modules"])
    assert "quadcatch.catching.assembly" in report["modules"]
    assert "mujoco" not in report["modules"]  # not even MuJoCo itself is loaded
