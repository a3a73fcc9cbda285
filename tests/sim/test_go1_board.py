"""The simulated Go1 board: binds loopback only, stops by itself, counts and drops malformed
datagrams, applies each motor's q/dq/Kp/Kd/τ to the MuJoCo Go1 exactly as the world's own command
would, and answers with LowState. Driven here by a plain socket speaking our codec (the adapter
over the real binding is tested in tests/hardware)."""

from __future__ import annotations

import math
import socket
import time

import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.robot import go1_wire as wire
from quadcatch.robot.go1_constants import N_JOINTS, kneel_q
from quadcatch.robot.interface import JointCommand
from quadcatch.sim.go1_board import (
    BoardConfig,
    Go1Board,
    WireFault,
    command_from_packet,
)
from quadcatch.sim.world import World


@pytest.fixture(scope="module")
def world() -> World:
    return World()


class Client:
    """A host speaking the wire format with our codec on a free loopback port."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(2.0)
        self.port = int(self.sock.getsockname()[1])

    def send(self, data: bytes, board: Go1Board) -> None:
        self.sock.sendto(data, ("127.0.0.1", board.port))

    def state(self) -> wire.LowStatePacket:
        data, _ = self.sock.recvfrom(4096)
        return wire.decode_low_state(data)

    def drain(self) -> None:
        self.sock.setblocking(False)
        try:
            while True:
                self.sock.recvfrom(4096)
        except BlockingIOError:
            pass
        finally:
            self.sock.settimeout(2.0)

    def close(self) -> None:
        self.sock.close()


def packet_of(cmd: JointCommand, seq: int = 0) -> wire.LowCmdPacket:
    """The LowCmd the adapter would send for ``cmd`` (all joints in servo mode with gains)."""
    p = wire.LowCmdPacket.passive()
    i = wire.SDK_MOTOR_INDEX
    p.q_rad[i], p.dq_rad_s[i], p.kp_nm_rad[i] = cmd.q_des_rad, cmd.dq_des_rad_s, cmd.kp_nm_rad
    p.kd_nms_rad[i], p.tau_nm[i] = cmd.kd_nms_rad, cmd.tau_ff_nm
    return wire.LowCmdPacket(
        p.mode, p.q_rad, p.dq_rad_s, p.tau_nm, p.kp_nm_rad, p.kd_nms_rad, reserve=seq
    )


def test_only_loopback_and_a_bounded_run_are_accepted():
    with pytest.raises(ConfigError, match="loopback"):
        BoardConfig(host="0.0.0.0")
    with pytest.raises(ConfigError, match="loopback"):
        BoardConfig(host="192.168.123.10")
    with pytest.raises(ConfigError, match="stops itself"):
        BoardConfig(max_run_s=math.inf)
    with pytest.raises(ConfigError, match="pace"):
        BoardConfig(pace="fast")
    with pytest.raises(ConfigError, match="wire fault"):
        WireFault("explode")
    assert BoardConfig(host="127.0.0.2").host == "127.0.0.2"


def test_binds_loopback_and_stops_by_itself(world):
    world.reset(0)
    board = Go1Board(world, BoardConfig(port=0, peer=None, max_run_s=0.2))
    assert board._sock.getsockname()[0] == "127.0.0.1"
    t0 = time.monotonic()
    board.run()  # returns by itself after max_run_s
    assert 0.2 <= time.monotonic() - t0 < 5.0
    assert board.counts.ticks > 20  # real time: about one tick per ms
    client = Client()
    board = Go1Board(world, BoardConfig(port=0, peer=None, max_packets=5, max_run_s=30))
    board.start()
    for _ in range(5):
        client.send(b"\x00" * 10, board)
    board._thread.join(5.0)  # ends after its 5th datagram
    assert not board.running and board.counts.received == 5
    client.close()


@pytest.mark.parametrize(
    ("mangle", "reason"),
    [
        (lambda d: d[:-1], "length"),
        (lambda d: d + b"\x00", "length"),
        (lambda d: b"\x00\x00" + d[2:], "head"),
        (lambda d: d[:2] + b"\xee" + d[3:], "level"),
        (lambda d: d[:-4] + bytes(b ^ 1 for b in d[-4:]), "crc"),
    ],
)
def test_malformed_datagrams_are_counted_and_never_applied(world, mangle, reason):
    world.reset(0)
    client = Client()
    board = Go1Board(world, BoardConfig(port=0, peer=("127.0.0.1", client.port), max_run_s=30))
    big = JointCommand.torque(np.full(N_JOINTS, 20.0))  # would throw the robot if applied
    pitch0 = world.trunk_pitch_rad()
    with board:
        client.send(mangle(wire.encode_low_cmd(packet_of(big))), board)
        time.sleep(0.1)
        assert board.counts.malformed[reason] == 1 and board.counts.applied == 0
        with board.lock:  # the robot still kneels on the reset's primed hold
            assert abs(np.degrees(world.trunk_pitch_rad() - pitch0)) < 0.5
    client.close()


def test_negative_gains_are_refused():
    p = packet_of(JointCommand.pd(kneel_q(), 60.0, 2.0))
    p.kp_nm_rad[4] = -1.0
    with pytest.raises(Exception, match="negative") as err:
        command_from_packet(wire.decode_low_cmd(wire.encode_low_cmd(p)), 2.0)
    assert err.value.reason == "value"


def test_stop_values_and_damping_mode_are_the_sdks_semantics():
    hold = JointCommand.pd(kneel_q(), 60.0, 2.0)
    p = packet_of(hold)
    fr_hip, fl_hip = int(wire.SDK_MOTOR_INDEX[0]), int(wire.SDK_MOTOR_INDEX[3])
    p.q_rad[fr_hip], p.kp_nm_rad[fr_hip] = wire.POS_STOP_F, 60.0  # no position target
    p.dq_rad_s[fr_hip] = wire.VEL_STOP_F  # no velocity target
    p.mode[fl_hip] = wire.MOTOR_MODE_DAMPING
    cmd, non_servo = command_from_packet(wire.decode_low_cmd(wire.encode_low_cmd(p)), 1.5)
    assert non_servo
    assert cmd.kp_nm_rad[0] == 0.0 and cmd.q_des_rad[0] == 0.0 and cmd.dq_des_rad_s[0] == 0.0
    assert cmd.kd_nms_rad[0] == 2.0  # damping kept, towards zero velocity
    assert (cmd.kp_nm_rad[3], cmd.kd_nms_rad[3], cmd.tau_ff_nm[3]) == (0.0, 1.5, 0.0)
    np.testing.assert_array_equal(cmd.kp_nm_rad[6:], 60.0)


def test_command_pace_is_the_world_driven_directly(world):
    """Command pace, one command at a time: the states the board answers are, to float32, the
    world stepped directly with the commands the datagrams decode to."""
    direct = World()
    direct.reset(0)
    world.reset(0)
    client = Client()
    board = Go1Board(
        world, BoardConfig(pace="command", port=0, peer=("127.0.0.1", client.port), max_run_s=30)
    )
    rng = np.random.default_rng(4)
    hold = world.kneel_hold_command()
    with board:
        client.state()  # the first state, sent at start
        client.drain()
        for k in range(1, 121):
            tau = hold.tau_ff_nm + rng.normal(0.0, 0.5, N_JOINTS)
            pkt = packet_of(JointCommand(hold.q_des_rad, hold.dq_des_rad_s, hold.kp_nm_rad,
                                         hold.kd_nms_rad, tau), seq=k)  # fmt: skip
            data = wire.encode_low_cmd(pkt)
            client.send(data, board)
            while (st := client.state()).reserve != k:  # held states in between carry k − 1
                pass
            cmd, _ = command_from_packet(wire.decode_low_cmd(data), 2.0)
            direct.robot.command(cmd)
            truth = direct.robot.step()
            i = wire.SDK_MOTOR_INDEX
            np.testing.assert_array_equal(st.q_rad[i], truth.q_rad.astype(np.float32))
            np.testing.assert_array_equal(st.dq_rad_s[i], truth.dq_rad_s.astype(np.float32))
            np.testing.assert_allclose(st.tau_est_nm[i], truth.tau_nm, atol=1 / 256)
            np.testing.assert_array_equal(st.imu_quat_wxyz, truth.imu_quat_wxyz.astype(np.float32))
            assert board.time_of_tick(st.tick) == direct.t_s
    assert board.counts.ticks == 120 and board.counts.applied == 120
    assert st.foot_force[0] == st.foot_force[1] == 0 and st.foot_force[2] > 0
    client.close()


def test_the_reused_state_datagram_is_the_codecs_bytes(world):
    """The board's preallocated LowState (constant fields set once, encoded outside the lock)
    sends exactly what encode_low_state makes of the same state, tick after tick, feet on the
    ground and torques of both signs."""
    world.reset(0)
    board = Go1Board(world, BoardConfig(port=0, peer=None, max_run_s=30))
    rng = np.random.default_rng(7)
    hold = world.kneel_hold_command()
    try:
        for k in range(40):
            tau = hold.tau_ff_nm + rng.normal(0.0, 3.0, N_JOINTS)
            board.handle(wire.encode_low_cmd(packet_of(JointCommand(
                hold.q_des_rad, hold.dq_des_rad_s, hold.kp_nm_rad, hold.kd_nms_rad, tau
            ), seq=k + 1)), ("127.0.0.1", 9), 0.0)  # fmt: skip
            data = board.step_tick(physics=k % 5 != 4)
            assert data == wire.encode_low_state(board.state_packet())
        assert wire.decode_low_state(data).foot_force[2] > 0
    finally:
        board._sock.close()


def test_time_of_tick_knows_the_last_4096_ticks_only(world):
    world.reset(0)
    board = Go1Board(world, BoardConfig(port=0, peer=None, max_run_s=30))
    try:
        with pytest.raises(KeyError):
            board.time_of_tick(1)  # nothing sent yet
        times = []
        for _ in range(4100):
            board.step_tick()
            times.append(world.t_s)
        board.step_tick(physics=False)  # held: a new tick, the same time
        assert board.time_of_tick(4101) == times[-1] == board.time_of_tick(4100)
        assert board.time_of_tick(4099) == times[-2] < times[-1]
        assert board.time_of_tick(6) == times[5] < times[6]  # the oldest kept
        for gone in (5, 0, 4102):
            with pytest.raises(KeyError):
                board.time_of_tick(gone)
    finally:
        board._sock.close()


def test_states_are_streamed_to_the_peer_and_follow_the_sender(world):
    world.reset(0)
    peer, other = Client(), Client()
    board = Go1Board(world, BoardConfig(port=0, peer=("127.0.0.1", peer.port), max_run_s=30))
    with board:
        ticks = [peer.state().tick for _ in range(5)]  # real time: states without commands
        assert ticks == sorted(ticks) and len(set(ticks)) == 5
        other.send(wire.encode_low_cmd(packet_of(world.kneel_hold_command())), board)
        assert other.state().tick > ticks[-1]  # now to whoever sent the last command
    peer.close()
    other.close()


@pytest.mark.parametrize("kind", ["drop", "mute", "stale_tick", "bad_crc", "delay"])
def test_wire_faults_change_what_is_sent(world, kind):
    world.reset(0)
    client = Client()
    fault = WireFault(kind, start_s=0.0, end_s=0.2, every=2, delay_s=0.03)
    board = Go1Board(
        world, BoardConfig(port=0, peer=("127.0.0.1", client.port), max_run_s=30, faults=(fault,))
    )
    got: list[bytes] = []
    t_first = None
    with board:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.4:
            try:
                data, _ = client.sock.recvfrom(4096)
            except TimeoutError:
                break
            if t_first is None:  # on the board's own clock: the fault window starts there
                t_first = time.monotonic() - board.t_start_s
            got.append(data)
    c = board.counts
    client.close()
    bad = [d for d in got if _invalid(d)]
    if kind == "drop":
        assert c.states_withheld > 50 and not bad
    elif kind == "mute":
        assert c.states_withheld > 100 and not bad and t_first is not None and t_first >= 0.19
    elif kind == "bad_crc":
        assert c.states_corrupted > 50 and len(bad) == c.states_corrupted
    elif kind == "stale_tick":
        ticks = [wire.decode_low_state(d).tick for d in got]
        assert ticks.count(ticks[0]) > 100  # the same tick, again and again, for 0.2 s
    else:
        assert c.states_delayed > 100 and t_first is not None and t_first >= 0.025


def _invalid(data: bytes) -> bool:
    try:
        wire.decode_low_state(data)
    except Exception:
        return True
    return False
