"""The real Go1 behind the :class:`~quadcatch.robot.interface.Robot` protocol, over Unitree's
legged SDK (``unitree_legged_sdk`` v3.8.x for the Go1, its pybind11 module ``robot_interface``).

The SDK's documented Python surface is all this module uses (its ``example_py/example_position.py``
and ``example_torque.py``)::

    udp = sdk.UDP(LOWLEVEL, 8080, "192.168.123.10", 8007)   # LOWLEVEL = 0xff
    safe = sdk.Safety(sdk.LeggedType.Go1)
    cmd, state = sdk.LowCmd(), sdk.LowState()
    udp.InitCmdData(cmd)
    loop:  udp.Recv(); udp.GetRecv(state)
           cmd.motorCmd[i].q / .dq / .Kp / .Kd / .tau = ...
           safe.PowerProtect(cmd, state, level)            # the SDK's own power protection
           udp.SetSend(cmd); udp.Send()

Motor indices ``FR_0 … RL_2`` (0…11: leg FR, FL, RR, RL × hip, thigh, calf) are quadcatch's joint
order, so the mapping is explicit (:data:`SDK_MOTOR_INDEX`) but the identity. The SDK's angles
are the URDF's, which the menagerie model (and so the simulator) shares. A joint with ``kp = 0``
gets ``q = PosStopF`` and, with ``kd = 0`` too, ``dq = VelStopF``: the SDK's way of switching the
motor's position/velocity loop off (``example_torque.py``).

The binding is imported only when a :class:`Go1LowLevelRobot` is made
(:func:`~quadcatch.hardware.go1_sdk.import_sdk`: a self-built one from ``$QUADCATCH_UNITREE_SDK``,
else PyPI's ``unitree_legged_sdk.robot_interface``, ``pip install 'quadcatch[go1]'``); a missing
one raises :class:`~quadcatch.errors.HardwareError` saying how to get it (see
``docs/hardware.md``). Every command should come through
:class:`~quadcatch.robot.safety.SafeRobot`; this adapter adds the SDK's own ``PowerProtect`` on
every send and a guard thread: when the control loop stops calling :meth:`Go1LowLevelRobot.step`
for ``guard_timeout_s`` (50 ms; a hung Python process), it sends the damping command itself,
since the motors would otherwise keep executing the last command.

What the binding does that the adapter relies on (measured on loopback,
``tests/hardware/test_go1_lowlevel.py``): its socket is bound to ``local_port`` and *connected*
to ``robot_ip:robot_port``, so the kernel drops states from any other address; a taken
``local_port`` is only printed ("Bind client ip&port failed"), so the adapter checks it first
(:class:`HardwareError`). ``Recv()`` drains the socket and keeps the newest
valid LowState (returns 0), returns −1 when nothing came and −3 when what came is malformed (CRC,
length, level flag); ``GetRecv`` then still gives the last valid one. ``PowerProtect`` returns
−1 and sets the motors' ``mode`` to 0 (damping) once the measured power Σ|τ̂ q̇| has exceeded
``100 W × level`` for a few consecutive calls; the adapter counts those.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import CONTROL_DT_S
from quadcatch.errors import HardwareError
from quadcatch.hardware.clock import EpisodeClock
from quadcatch.hardware.go1_sdk import import_sdk
from quadcatch.robot.go1_constants import N_JOINTS
from quadcatch.robot.go1_wire import (
    HIGHLEVEL,
    LOWLEVEL,
    MOTOR_MODE_SERVO,
    POS_STOP_F,
    SDK_MOTOR_INDEX,
    SDK_MOTOR_NAMES,
    VEL_STOP_F,
    bind_udp_once,
)
from quadcatch.robot.interface import JointCommand, RobotState

__all__ = [
    "HIGHLEVEL",
    "LOWLEVEL",
    "MOTOR_MODE_SERVO",
    "POS_STOP_F",
    "SDK_MOTOR_INDEX",
    "SDK_MOTOR_NAMES",
    "VEL_STOP_F",
    "Go1Config",
    "Go1LowLevelRobot",
    "import_sdk",
]

RECV_NOTHING = -1  # Recv(): no datagram waiting


@dataclass(frozen=True)
class Go1Config:
    """How to reach the Go1's low-level controller.

    Attributes:
        robot_ip: the Go1's MCU on its Ethernet (192.168.123.10 on a stock Go1).
        robot_port: its low-level UDP port (8007).
        local_port: our UDP port (8080); 0 = any free port (loopback tests).
        control_dt_s: control period [s]; quadcatch controls at 1 kHz (CONTRACT), the SDK's
            Python examples at 500 Hz.
        power_protect_level: the SDK's ``Safety.PowerProtect`` factor, 1 … 10 (bigger allows
            more power); always applied.
        kd_close_nms_rad: damping sent by :meth:`Go1LowLevelRobot.close` and by the guard
            [N m s/rad].
        guard_timeout_s: if the control loop does not call ``step`` for this long, a background
            guard thread sends the damping command itself (the motors would otherwise keep the
            last command while Python hangs); ``None`` = no guard.
        sdk_path: folder with ``robot_interface*.so`` (else ``$QUADCATCH_UNITREE_SDK``, else the
            PyPI wheel).
        stamp_sequence: write a sequence number into each LowCmd's last reserved word (the
            simulated board echoes it in LowState's, which is how the loopback measures the
            command-to-state latency); off for a real robot.
        record_timing: keep when each command left and each new state arrived (with the
            echoed sequence number) in :attr:`Go1LowLevelRobot.timing`.
        first_state_timeout_s: how long the constructor waits for the first LowState [s]
            (without one, :meth:`Go1LowLevelRobot.state` raises).
    """

    robot_ip: str = "192.168.123.10"
    robot_port: int = 8007
    local_port: int = 8080
    control_dt_s: float = CONTROL_DT_S
    power_protect_level: int = 1
    kd_close_nms_rad: float = 2.0
    guard_timeout_s: float | None = 0.05
    sdk_path: str | None = None
    stamp_sequence: bool = False
    record_timing: bool = False
    first_state_timeout_s: float = 1.0

    def __post_init__(self) -> None:
        require_positive("control_dt_s", self.control_dt_s)
        require(
            1 <= self.power_protect_level <= 10,
            f"power_protect_level must be 1 … 10 (the SDK's PowerProtect factor), got "
            f"{self.power_protect_level}",
        )
        require_non_negative("kd_close_nms_rad", self.kd_close_nms_rad)
        require_non_negative("first_state_timeout_s", self.first_state_timeout_s)
        if self.guard_timeout_s is not None:
            require(
                self.guard_timeout_s >= 5 * self.control_dt_s,
                f"guard_timeout_s must be ≥ 5 control periods ({5 * self.control_dt_s} s), got "
                f"{self.guard_timeout_s}",
            )
        require(
            0 < self.robot_port < 65536,
            f"robot_port must be a UDP port 1 … 65535, got {self.robot_port}",
        )
        require(
            0 <= self.local_port < 65536,
            f"local_port must be a UDP port 1 … 65535 (or 0: any free port), got {self.local_port}",
        )


@dataclass
class LinkTiming:
    """When commands left and new states arrived on the adapter's clock [s]
    (``Go1Config.record_timing``).

    Attributes:
        sent: (sequence number, time) of every command sent.
        fresh: (arrival time, board tick, echoed sequence number) of every new state.
    """

    sent: list[tuple[int, float]]
    fresh: list[tuple[float, int, int]]


class Go1LowLevelRobot:
    """The Go1 over the legged SDK's low-level UDP.

    Args:
        cfg: connection settings.
        clock: the episode clock [s] (shared with the camera and the safety layer).
        sleep: how to wait (``time.sleep``; tests pass one that advances a fake clock).
        send_enabled: ``False`` never sends a motor command (dry run): only state is read.
        sdk: the ``robot_interface`` module; imported lazily when None.
    """

    def __init__(
        self,
        cfg: Go1Config | None = None,
        *,
        clock: Callable[[], float] | None = None,
        sleep: Callable[[float], None] = time.sleep,
        send_enabled: bool = True,
        sdk: ModuleType | Any | None = None,
    ) -> None:
        self.cfg = cfg if cfg is not None else Go1Config()
        self._sdk = sdk if sdk is not None else import_sdk(self.cfg.sdk_path)
        self._clock: Callable[[], float] = clock if clock is not None else EpisodeClock()
        self._sleep = sleep
        self.send_enabled = send_enabled
        s = self._sdk
        _check_port_free(self.cfg.local_port)
        self._udp: Any = None
        self._safe: Any = None
        try:
            self._udp = s.UDP(LOWLEVEL, self.cfg.local_port, self.cfg.robot_ip, self.cfg.robot_port)
            self._safe = s.Safety(s.LeggedType.Go1)
            self._cmd = s.LowCmd()
            self._low = s.LowState()
            self._udp.InitCmdData(self._cmd)
        except (OSError, RuntimeError) as exc:
            raise HardwareError(
                f"could not open the Go1 low-level UDP link to {self.cfg.robot_ip}:"
                f"{self.cfg.robot_port}: {exc}; check the Ethernet cable and that this host is on "
                "192.168.123.x"
            ) from None
        self._command: JointCommand | None = None
        self._last_tick: int | None = None
        self._state: RobotState | None = None
        self._t_next = float(self._clock())
        self.n_sent = 0
        self.n_received = 0
        self.n_guard_stops = 0
        self.n_recv_nothing = 0  # Recv() found no datagram
        self.n_recv_rejected = 0  # Recv() found only malformed ones (CRC, length, level)
        self.n_repeated_tick = 0  # a valid LowState whose tick was not new
        self.n_power_protect = 0  # PowerProtect refused the command (returned −1)
        self.timing: LinkTiming | None = LinkTiming([], []) if self.cfg.record_timing else None
        self._lock = threading.Lock()  # the UDP link is shared with the guard thread
        self._last_step = float(self._clock())
        self._guard: threading.Thread | None = None
        self._closing = threading.Event()
        deadline = float(self._clock()) + self.cfg.first_state_timeout_s
        self._receive()
        while self._state is None and float(self._clock()) < deadline:
            self._sleep(self.cfg.control_dt_s)
            self._receive()

    # -- Robot protocol -----------------------------------------------------------------------
    @property
    def control_dt_s(self) -> float:
        return self.cfg.control_dt_s

    def state(self) -> RobotState:
        """The latest state received; its ``t_s`` is when it arrived, so a robot that stopped
        answering shows up as a stale state to the watchdog."""
        if self._state is None:
            raise HardwareError(
                "no LowState received from the Go1 yet; is it powered, in low-level mode "
                "(L2+A, L2+B, L1+L2+Start on the remote) and reachable on 192.168.123.10?"
            )
        return self._state

    def command(self, cmd: JointCommand) -> None:
        self._command = cmd

    def step(self) -> RobotState:
        """Send the pending command (unless dry run), wait for the next tick, read the state."""
        if self._udp is None:
            raise HardwareError("the Go1 link is closed (Go1LowLevelRobot.close() was called)")
        self._last_step = float(self._clock())
        if self.send_enabled and self._command is not None:
            with self._lock:
                self._send(self._command)
            self._start_guard()
        self._t_next += self.cfg.control_dt_s
        now = float(self._clock())
        if self._t_next > now:
            self._sleep(self._t_next - now)
        else:
            self._t_next = now  # late: do not try to catch up with a burst
        with self._lock:
            self._receive()
        self._last_step = float(self._clock())
        return self.state()

    # -- extras -------------------------------------------------------------------------------
    def close(self) -> None:
        """Stop the guard, leave the motors in damping mode (kp = 0, kd = kd_close) and release
        the SDK's link (idempotent)."""
        self._closing.set()
        if self._guard is not None:
            self._guard.join(timeout=1.0)
        if self._udp is None:
            return
        with self._lock:
            if self.send_enabled:
                self._send(self._damping())
            self._udp = self._safe = None  # the binding closes its socket (and says so)

    def guard_check(self) -> bool:
        """Send the damping command if ``step`` has not been called for ``guard_timeout_s``
        (the guard thread calls this every few ms; returns whether it sent)."""
        timeout = self.cfg.guard_timeout_s
        if timeout is None or not self.send_enabled or self._udp is None:
            return False
        if float(self._clock()) - self._last_step <= timeout:
            return False
        with self._lock:
            self._command = self._damping()
            self._send(self._command)
        self.n_guard_stops += 1
        return True

    def _damping(self) -> JointCommand:
        z = np.zeros(N_JOINTS)
        return JointCommand(z, z, z, np.full(N_JOINTS, self.cfg.kd_close_nms_rad), z)

    def _start_guard(self) -> None:
        if self._guard is not None or self.cfg.guard_timeout_s is None:
            return
        period = min(0.01, self.cfg.guard_timeout_s / 5)

        def run() -> None:
            while not self._closing.wait(period):
                self.guard_check()

        self._guard = threading.Thread(target=run, name="quadcatch-go1-guard", daemon=True)
        self._guard.start()

    @property
    def tick(self) -> int | None:
        """The board's ``tick`` of the current state (None before the first)."""
        return self._last_tick

    def link_counts(self) -> dict[str, int]:
        """What the link did: commands sent, new states, empty and rejected receives, repeated
        ticks, PowerProtect refusals, guard stops."""
        return {
            "sent": self.n_sent,
            "received": self.n_received,
            "recv_nothing": self.n_recv_nothing,
            "recv_rejected": self.n_recv_rejected,
            "repeated_tick": self.n_repeated_tick,
            "power_protect": self.n_power_protect,
            "guard_stops": self.n_guard_stops,
        }

    @property
    def raw_state(self) -> Any:
        """The SDK's ``LowState`` (battery, foot forces, remote) for diagnostics."""
        return self._low

    def _send(self, cmd: JointCommand) -> None:
        mc = self._cmd.motorCmd
        for j in range(N_JOINTS):
            m = mc[int(SDK_MOTOR_INDEX[j])]
            kp = float(cmd.kp_nm_rad[j])
            kd = float(cmd.kd_nms_rad[j])
            m.mode = MOTOR_MODE_SERVO
            m.q = float(cmd.q_des_rad[j]) if kp > 0 else POS_STOP_F
            m.dq = float(cmd.dq_des_rad_s[j]) if (kd > 0 or kp > 0) else VEL_STOP_F
            m.Kp = kp
            m.Kd = kd
            m.tau = float(cmd.tau_ff_nm[j])
        self._cmd.levelFlag = LOWLEVEL
        seq = self.n_sent + 1
        if self.cfg.stamp_sequence:
            self._cmd.reserve = seq & 0xFFFFFFFF
        if self._safe.PowerProtect(self._cmd, self._low, int(self.cfg.power_protect_level)) < 0:
            self.n_power_protect += 1
        self._udp.SetSend(self._cmd)
        self._udp.Send()
        self.n_sent = seq
        if self.timing is not None:
            self.timing.sent.append((seq, float(self._clock())))

    def _receive(self) -> None:
        code = self._udp.Recv()
        if code == RECV_NOTHING:
            self.n_recv_nothing += 1
            return
        if code < 0:
            self.n_recv_rejected += 1
            return
        self._udp.GetRecv(self._low)
        low = self._low
        tick = int(low.tick)
        if self._state is not None and tick == self._last_tick:
            self.n_repeated_tick += 1
            return  # nothing new: the state keeps its arrival time and goes stale
        self._last_tick = tick
        ms = low.motorState
        idx = SDK_MOTOR_INDEX
        q = np.array([ms[int(i)].q for i in idx], dtype=float)
        dq = np.array([ms[int(i)].dq for i in idx], dtype=float)
        tau = np.array([ms[int(i)].tauEst for i in idx], dtype=float)
        imu = low.imu
        self._state = RobotState(
            t_s=float(self._clock()),
            q_rad=q,
            dq_rad_s=dq,
            tau_nm=tau,
            imu_quat_wxyz=np.array(imu.quaternion, dtype=float),  # SDK order (w, x, y, z)
            imu_gyro_rad_s=np.array(imu.gyroscope, dtype=float),
            imu_acc_m_s2=np.array(imu.accelerometer, dtype=float),
        )
        self.n_received += 1
        if self.timing is not None:
            self.timing.fresh.append((self._state.t_s, tick, int(low.reserve)))


def _check_port_free(port: int) -> None:
    """The binding prints "Bind client ip&port failed" and carries on when ``port`` is taken
    (its states would then go to the other process): check first."""
    if port == 0:
        return
    try:
        bind_udp_once("0.0.0.0", port)
    except OSError as exc:
        raise HardwareError(
            f"local UDP port {port} is taken ({exc}); another quadcatch run or SDK program is "
            "talking to a robot: stop it, or choose another Go1Config.local_port"
        ) from None
