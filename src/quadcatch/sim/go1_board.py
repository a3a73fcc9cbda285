"""A simulated Go1 controller board on loopback: the MuJoCo Go1 behind the SDK's UDP wire format.

:class:`Go1Board` binds a UDP socket to a loopback address only and sends ``LowState`` datagrams
(:mod:`quadcatch.robot.go1_wire`: motor q, dq, τ̂, the IMU quaternion, gyroscope,
accelerometer and roll-pitch-yaw, the four foot contact forces [N], the tick) to the address the
last valid command came from, or to ``BoardConfig.peer`` before any has come (the SDK's default
client port 127.0.0.1:8080), so that a dry run, which sends nothing, reads state too. Whether
the real board streams without being sent commands is not documented; this one does. Two paces:

* ``realtime`` (``quadcatch sim board``): like the robot, the board runs on the wall clock at
  the world's control rate (1 kHz): each tick it steps the world once
  (:meth:`World.step_control`, through the actuator model) with the latest valid command and
  sends the new state. A tick started more than a period late is a ``late_tick``; more than
  ``max_catch_up_ticks`` behind, the rest are given up (``slipped_ticks``).
* ``command`` (the loopback episode): one control tick of physics per valid command, answered at
  once, so that the simulation is the same however fast the machine is (commands that queued
  up behind a slow tick are taken together: the last one is applied, for one tick — so the
  answers never fall further behind); while no command comes for a control period the board
  keeps sending its state with a new tick, the physics held.
  :meth:`Go1Board.time_of_tick` maps a state's tick to the world's time.

Each datagram is decoded (:func:`~quadcatch.robot.go1_wire.decode_low_cmd`); a malformed, short,
long or CRC-failing one, or one with a negative or non-finite gain, is counted by its reason and
dropped, never applied. Per motor (the SDK's motor order, :data:`SDK_MOTOR_INDEX`), in servo mode
(0x0A) the command is ``τ = K_p (q − q̂) + K_d (q̇ − q̂̇) + τ_ff`` with ``q = PosStopF`` switching the
position term off and ``q̇ = VelStopF`` meaning no velocity target (q̇ = 0); in any other mode
(the SDK's ``PowerProtect`` sets 0, damping) ``τ = −K_d,damp q̂̇`` with ``K_d,damp =
BoardConfig.damping_kd_nms_rad`` — an ASSUMPTION, the firmware's damping is not published.

It stops by itself: after ``max_run_s`` of wall time or ``max_packets`` received datagrams,
or when :meth:`Go1Board.stop` is called. :class:`WireFault` windows make it drop, delay, corrupt,
freeze or withhold its states (the wire-fault tests and ``quadcatch sim board --fault``).

Not simulated: motor temperatures, ddq, the battery (SOC 100 %), the remote.
"""

from __future__ import annotations

import ipaddress
import math
import select
import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

from quadcatch.config import require, require_non_negative
from quadcatch.errors import ConfigError, WireError
from quadcatch.robot.go1_constants import LEGS, foot_geom
from quadcatch.robot.go1_wire import (
    MOTOR_MODE_SERVO,
    N_MOTOR_SLOTS,
    POS_STOP_F,
    SDK_MOTOR_INDEX,
    VEL_STOP_F,
    LowCmdPacket,
    LowStatePacket,
    LowStateWriter,
    bind_udp_once,
    decode_low_cmd,
)
from quadcatch.robot.interface import JointCommand
from quadcatch.sim.world import World

WIRE_FAULTS: tuple[str, ...] = ("drop", "delay", "mute", "stale_tick", "bad_crc")
PACES: tuple[str, ...] = ("realtime", "command")
MALFORMED: tuple[str, ...] = ("length", "head", "level", "crc", "value")


@dataclass(frozen=True)
class WireFault:
    """One fault of the board's states over a window of board time ``[start_s, end_s)``.

    Attributes:
        kind: ``drop`` (send none of every ``every`` states), ``delay`` (send each ``delay_s``
            late), ``mute`` (send nothing, keep receiving and simulating), ``stale_tick``
            (keep sending the last state sent before the window, tick and all), ``bad_crc``
            (break the CRC of every ``every``-th state).
        start_s: window start, board time [s].
        end_s: window end [s] (``inf``: to the end).
        every: ``drop`` / ``bad_crc``: every n-th state in the window (1 = all).
        delay_s: ``delay``: how late [s].
    """

    kind: str
    start_s: float = 0.0
    end_s: float = math.inf
    every: int = 1
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        require(
            self.kind in WIRE_FAULTS,
            f"wire fault must be one of {', '.join(WIRE_FAULTS)}, got {self.kind!r}",
        )
        require_non_negative("WireFault.start_s", self.start_s)
        require(self.end_s > self.start_s, f"WireFault.end_s must be > start_s, got {self}")
        require(self.every >= 1, f"WireFault.every must be ≥ 1, got {self.every}")
        require_non_negative("WireFault.delay_s", self.delay_s)

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


@dataclass(frozen=True)
class BoardConfig:
    """The simulated board.

    Attributes:
        pace: ``realtime`` (the wall clock) or ``command`` (one tick per command).
        host: the address to bind; only loopback addresses (127.0.0.0/8, ::1) are accepted.
        port: its UDP port (the Go1's 8007); 0 = any free port (:attr:`Go1Board.port`).
        peer: where states go until a valid command arrives (then: to its sender); ``None`` =
            nowhere until then.
        max_run_s: wall time after which the board stops by itself [s].
        max_packets: number of received datagrams after which it stops (``None``: no limit).
        damping_kd_nms_rad: motor damping in a non-servo mode [N m s/rad] (ASSUMPTION).
        max_catch_up_ticks: a board more than this many ticks behind its schedule gives the
            rest up (counted as ``slipped_ticks``) instead of stepping them in a burst.
        faults: :class:`WireFault` windows.
        record: keep every applied command with its arrival time (:attr:`Go1Board.applied`).
    """

    pace: str = "realtime"
    host: str = "127.0.0.1"
    port: int = 8007
    peer: tuple[str, int] | None = ("127.0.0.1", 8080)
    max_run_s: float = 60.0
    max_packets: int | None = None
    damping_kd_nms_rad: float = 2.0
    max_catch_up_ticks: int = 20
    faults: tuple[WireFault, ...] = ()
    record: bool = False

    def __post_init__(self) -> None:
        require(self.pace in PACES, f"pace must be one of {', '.join(PACES)}, got {self.pace!r}")
        try:
            loopback = ipaddress.ip_address(self.host).is_loopback
        except ValueError:
            loopback = False
        require(
            loopback,
            f"the simulated board binds only to a loopback address (127.0.0.1), got "
            f"{self.host!r}; it is not meant to be reachable from a network",
        )
        require(0 <= self.port < 65536, f"port must be 0 … 65535, got {self.port}")
        require(
            0 < self.max_run_s < math.inf,
            f"max_run_s must be a finite time > 0 [s] (the board stops itself), got "
            f"{self.max_run_s}",
        )
        if self.max_packets is not None:
            require(self.max_packets >= 1, f"max_packets must be ≥ 1, got {self.max_packets}")
        require_non_negative("damping_kd_nms_rad", self.damping_kd_nms_rad)
        require(self.max_catch_up_ticks >= 0, "max_catch_up_ticks must be ≥ 0")


class BoardHooks(Protocol):
    """What runs around each physics tick besides the robot (an episode's thrower, camera and
    judge); called with the board's lock held."""

    def before_step(self, world: World) -> None: ...

    def after_step(self, world: World, t_before_s: float) -> None: ...


@dataclass
class AppliedCommand:
    """A command the board applied: arrival time on the board's clock [s], the sequence number
    in its reserved word, the board tick it arrived in, and the command."""

    t_s: float
    seq: int
    tick: int
    command: JointCommand


@dataclass
class BoardCounts:
    """What the board did (:meth:`to_dict` is the ``sim board --json`` output)."""

    received: int = 0
    applied: int = 0
    malformed: dict[str, int] = field(default_factory=lambda: dict.fromkeys(MALFORMED, 0))
    non_servo: int = 0
    ticks: int = 0
    late_ticks: int = 0
    slipped_ticks: int = 0
    states_sent: int = 0
    states_withheld: int = 0
    states_delayed: int = 0
    states_corrupted: int = 0
    step_s: float = 0.0  # wall time spent in the ticks (hooks, physics, encoding) [s]

    def to_dict(self) -> dict[str, object]:
        return dict(self.__dict__, malformed=dict(self.malformed))


def command_from_packet(pkt: LowCmdPacket, damping_kd_nms_rad: float) -> tuple[JointCommand, bool]:
    """The 12 joints' command a decoded LowCmd gives (module docstring), and whether any motor
    was in a non-servo mode.

    Raises:
        WireError: a negative or non-finite value (reason ``"value"``).
    """
    i = SDK_MOTOR_INDEX
    q = pkt.q_rad[i]
    dq = pkt.dq_rad_s[i]
    kp = pkt.kp_nm_rad[i]  # fancy indexing: copies, written below
    kd = pkt.kd_nms_rad[i]
    tau = pkt.tau_nm[i]
    if not (np.isfinite(q).all() and np.isfinite(dq).all()):
        raise WireError("value", "a LowCmd with a non-finite q or dq")
    if kp.min() < 0 or kd.min() < 0:
        raise WireError("value", "a LowCmd with a negative Kp or Kd")
    no_pos = q == np.float32(POS_STOP_F)
    kp[no_pos] = 0.0
    q = np.where(no_pos, 0.0, q)
    dq = np.where(dq == VEL_STOP_F, 0.0, dq)
    servo = pkt.mode[i] == MOTOR_MODE_SERVO
    non_servo = not bool(servo.all())
    if non_servo:
        off = ~servo
        kp[off], tau[off], dq[off], kd[off] = 0.0, 0.0, 0.0, damping_kd_nms_rad
    return JointCommand(q, dq, kp, kd, tau), non_servo


class Go1Board:
    """The simulated board (module docstring) around ``world``.

    Args:
        world: the simulated Go1 (reset by the caller); the board owns its stepping.
        cfg: the board's settings.
        hooks: what else runs each tick (an episode's thrower, camera and judge).
        lock: taken around every access to ``world`` (shared with a caller that reads it).
        clock: the board's clock [s] (``time.monotonic``; an episode passes its episode clock).
    """

    def __init__(
        self,
        world: World,
        cfg: BoardConfig | None = None,
        *,
        hooks: BoardHooks | None = None,
        lock: threading.Lock | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.world = world
        self.cfg = cfg if cfg is not None else BoardConfig()
        self.hooks = hooks
        self.lock = lock if lock is not None else threading.Lock()
        self.clock = clock
        self.counts = BoardCounts()
        self.applied: list[AppliedCommand] = []
        self.tick = 0
        self.last_seq = 0
        self._times: deque[tuple[int, float]] = deque(maxlen=4096)  # (tick, world time)
        self._peer = self.cfg.peer
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._delayed: deque[tuple[float, bytes, tuple[str, int]]] = deque()
        self._frozen: bytes | None = None
        self._last_sent: bytes | None = None
        self._n_fault = 0
        self.t_start_s = math.nan
        self._feet = _FootForces(world)
        self._writer = LowStateWriter()  # the state datagram, reused every tick
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((self.cfg.host, self.cfg.port))
        except OSError as exc:
            self._sock.close()
            raise ConfigError(
                f"the simulated board cannot bind {self.cfg.host}:{self.cfg.port} ({exc}); is "
                "another board running? choose another port (0 = any free one)"
            ) from None
        self._sock.setblocking(False)
        self.port: int = int(self._sock.getsockname()[1])

    # -- the pure-ish core ----------------------------------------------------------------------
    def handle(self, data: bytes, addr: tuple[str, int], t_s: float) -> bool:
        """One received datagram: decode, check, apply (returns whether it was applied)."""
        self.counts.received += 1
        try:
            pkt = decode_low_cmd(data)
            cmd, non_servo = command_from_packet(pkt, self.cfg.damping_kd_nms_rad)
        except WireError as exc:
            self.counts.malformed[exc.reason] += 1
            return False
        with self.lock:
            self.world.robot.command(cmd)
        self.counts.applied += 1
        self.counts.non_servo += int(non_servo)
        self.last_seq = pkt.reserve
        self._peer = (addr[0], int(addr[1]))
        if self.cfg.record:
            self.applied.append(AppliedCommand(t_s, pkt.reserve, self.tick, cmd))
        return True

    def state_packet(self) -> LowStatePacket:
        """The LowState of the world now (measured state only, as a real board reports)."""
        st = self.world.measured_state()
        q = np.zeros(N_MOTOR_SLOTS)
        dq = np.zeros(N_MOTOR_SLOTS)
        tau = np.zeros(N_MOTOR_SLOTS)
        q[SDK_MOTOR_INDEX], dq[SDK_MOTOR_INDEX], tau[SDK_MOTOR_INDEX] = (
            st.q_rad, st.dq_rad_s, st.tau_nm
        )  # fmt: skip
        return LowStatePacket(
            q_rad=q,
            dq_rad_s=dq,
            tau_est_nm=tau,
            imu_quat_wxyz=st.imu_quat_wxyz,
            imu_gyro_rad_s=st.imu_gyro_rad_s,
            imu_acc_m_s2=st.imu_acc_m_s2,
            imu_rpy_rad=_rpy(st.imu_quat_wxyz),
            foot_force=self._feet.newtons(),
            tick=self.tick,
            reserve=self.last_seq,
        )

    def step_tick(self, physics: bool = True) -> bytes:
        """One board tick: the hooks and one control tick of physics (unless ``physics`` is
        False: the world held), then the new state's datagram."""
        t0 = time.perf_counter()
        with self.lock:
            w = self.world
            if physics:
                t_before = w.t_s
                if self.hooks is not None:
                    self.hooks.before_step(w)
                w.step_control()
                if self.hooks is not None:
                    self.hooks.after_step(w, t_before)
                self.counts.ticks += 1
            self.tick += 1
            self._times.append((self.tick, w.t_s))
            st = w.measured_state()  # copies: encoded below without the lock
            feet = self._feet.newtons()
            tick, seq = self.tick, self.last_seq
        data = self._writer.encode(
            st.q_rad, st.dq_rad_s, st.tau_nm, st.imu_quat_wxyz, st.imu_gyro_rad_s,
            st.imu_acc_m_s2, _rpy(st.imu_quat_wxyz), feet, tick, seq,
        )  # fmt: skip
        self.counts.step_s += time.perf_counter() - t0
        return data

    def time_of_tick(self, tick: int) -> float:
        """The world's time [s] of the state sent with ``tick`` (one of the last 4096)."""
        times = self._times  # appended to by the board thread: indexed, never iterated
        for _ in range(8):
            if not times:
                break
            i = tick - times[-1][0] - 1  # ticks are consecutive: the newest is at -1
            if not -len(times) <= i < 0:
                break
            k, t = times[i]
            if k == tick:
                return t
            # a tick was appended between the two reads: index again
        raise KeyError(f"tick {tick} is not among the board's last {len(self._times)} states")

    # -- the loop (IO) --------------------------------------------------------------------------
    def run(self) -> None:
        """Serve until stopped (:meth:`stop`, ``max_run_s``, ``max_packets``)."""
        self.t_start_s = float(self.clock())
        self._send(self.step_tick(physics=False), 0.0)
        serve = self._serve_commands if self.cfg.pace == "command" else self._serve_realtime
        try:
            serve()
            self._drain(float(self.clock()), step=False)  # what came before the stop counts
        finally:
            self._sock.close()

    def _running(self, now: float) -> bool:
        return not (
            self._stop.is_set()
            or now - self.t_start_s >= self.cfg.max_run_s
            or self._packets_done()
        )

    def _serve_realtime(self) -> None:
        dt = self.world.cfg.control_dt_s
        clock, t0, k = self.clock, self.t_start_s, 0
        while self._running(now := float(clock())):
            self._drain(now, step=False)
            self._flush_delayed(now)
            due = t0 + (k + 1) * dt
            if now >= due:
                behind = int((now - due) / dt)
                if behind > self.cfg.max_catch_up_ticks:
                    skip = behind - self.cfg.max_catch_up_ticks
                    self.counts.slipped_ticks += skip
                    k += skip
                if now - due > dt:
                    self.counts.late_ticks += 1
                k += 1
                self._send(self.step_tick(), now - t0)
                continue
            wake = min(due, self._delayed[0][0]) if self._delayed else due
            select.select([self._sock], [], [], max(0.0, wake - now))

    def _serve_commands(self) -> None:
        dt = self.world.cfg.control_dt_s
        clock, t0 = self.clock, self.t_start_s
        last_sent = t0
        while self._running(now := float(clock())):
            self._flush_delayed(now)
            if now - last_sent >= dt:  # no command for a period: the state again, held
                self._send(self.step_tick(physics=False), now - t0)
                last_sent = now
            wake = last_sent + dt
            if self._delayed:
                wake = min(wake, self._delayed[0][0])
            ready, _, _ = select.select([self._sock], [], [], max(0.0, wake - now))
            if ready and self._drain(float(clock()), step=True):
                last_sent = float(clock())

    def start(self) -> Go1Board:
        """Run the loop on a daemon thread."""
        self._thread = threading.Thread(target=self.run, name="quadcatch-go1-board", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 2.0) -> None:
        """Stop the loop and wait for it (the socket is closed)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def __enter__(self) -> Go1Board:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _packets_done(self) -> bool:
        n = self.cfg.max_packets
        return n is not None and self.counts.received >= n

    def _drain(self, t_s: float, *, step: bool) -> bool:
        """Handle every waiting datagram; with ``step`` (command pace) a batch with an applied
        command is one tick of physics (with the last of them), answered at once. Returns
        whether a state was sent."""
        pending = False
        while True:
            try:
                data, addr = self._sock.recvfrom(2048)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP port unreachable from an earlier send
                continue
            applied = self.handle(data, addr, t_s - self.t_start_s)
            if step and applied:
                pending = True
            if self._packets_done():
                break
        if step and pending:  # one tick per drained batch: commands queued behind a slow
            self._send(self.step_tick(), t_s - self.t_start_s)  # board are coalesced
            return True
        return False

    def _send(self, data: bytes, t_board_s: float) -> None:
        """Send one state to the peer, through the active wire faults."""
        peer = self._peer
        if peer is None:
            return
        for f in self.cfg.faults:
            if not f.active(t_board_s):
                if f.kind == "stale_tick":
                    self._frozen = None
                continue
            if f.kind == "mute":
                self.counts.states_withheld += 1
                return
            if f.kind == "stale_tick":
                if self._frozen is None:
                    self._frozen = self._last_sent or data
                data = self._frozen
            self._n_fault += 1
            if f.kind == "drop" and self._n_fault % f.every == 0:
                self.counts.states_withheld += 1
                return
            if f.kind == "bad_crc" and self._n_fault % f.every == 0:
                data = data[:-4] + bytes(b ^ 0xFF for b in data[-4:])
                self.counts.states_corrupted += 1
            if f.kind == "delay":
                self._delayed.append((float(self.clock()) + f.delay_s, data, peer))
                self.counts.states_delayed += 1
                return
        self._sendto(data, peer)
        self._last_sent = data

    def _flush_delayed(self, now: float) -> None:
        while self._delayed and self._delayed[0][0] <= now:
            _, data, peer = self._delayed.popleft()
            self._sendto(data, peer)

    def _sendto(self, data: bytes, peer: tuple[str, int]) -> None:
        try:
            self._sock.sendto(data, peer)
            self.counts.states_sent += 1
        except OSError:  # nobody listening yet (ICMP port unreachable) or buffer full
            pass


class _FootForces:
    """The normal contact force on each foot geom [N] (FR, FL, RR, RL)."""

    def __init__(self, world: World) -> None:
        m = world.model
        self._world = world
        self._foot = {int(m.geom(foot_geom(leg)).id): i for i, leg in enumerate(LEGS)}
        self._ids = np.array(sorted(self._foot))
        self._f6 = np.zeros(6)

    def newtons(self) -> np.ndarray:
        m, d = self._world.model, self._world.data
        out = np.zeros(len(LEGS))
        n = d.ncon
        if n == 0:
            return out
        g = d.contact.geom[:n]
        rows = np.nonzero(np.isin(g, self._ids).any(axis=1))[0]
        for r in rows.tolist():
            mujoco.mj_contactForce(m, d, r, self._f6)
            a, b = (int(x) for x in g[r])
            leg = self._foot.get(a, self._foot.get(b))
            if leg is not None:
                out[leg] += abs(float(self._f6[0]))
        return out


def _rpy(q_wxyz: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (Z-Y-X Euler angles) of a unit quaternion [rad]."""
    w, x, y, z = (float(v) for v in q_wxyz)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port that is free on ``host`` now (for a link whose two ends must know it)."""
    return bind_udp_once(host)


__all__ = [
    "MALFORMED",
    "PACES",
    "WIRE_FAULTS",
    "AppliedCommand",
    "BoardConfig",
    "BoardCounts",
    "BoardHooks",
    "Go1Board",
    "WireFault",
    "command_from_packet",
    "free_udp_port",
]
