"""The Go1's low-level UDP wire format: ``LowCmd`` (614 bytes) and ``LowState`` (807 bytes).

The structs are Unitree's (``include/unitree_legged_sdk/comm.h`` of unitreerobotics/
unitree_legged_sdk, branch ``go1``, v3.8), but the SDK does not send them as laid out in memory:
``LOW_CMD_LENGTH`` / ``LOW_STATE_LENGTH`` are "shorter than sizeof", because on the wire some
fields are fixed-point. The packed layout below follows the open reimplementation
Bin4ry/free-dog-sdk (``ucl/lowCmd.py``, ``ucl/lowState.py``, ``ucl/common.py``) and was checked,
field by field, against the SDK's own binding (``unitree_legged_sdk.robot_interface`` 3.8.20231105
from PyPI) on loopback: what its ``Send()`` writes, and what its ``Recv()``/``GetRecv()`` read
back from packets made here (``tests/robot/test_go1_wire.py``). The binding is the judge where the
two sources differ.

Per motor, ``LowCmd`` (27 bytes): ``mode`` u8, ``q`` f32, ``dq`` f32, ``tau`` i16 = τ·256,
``Kp`` i16 = K_p·32, ``Kd`` i16 = K_d·16, 3 × u32 reserve. The SDK converts with C's
float → integer cast: truncation towards zero, then the low 16 bits — so a torque of 128 N m or
more wraps to the opposite sign (the safety layer's limits, ≤ 35.55 N m, stay far from it).
Resolution: 1/256 N m, 1/32 N m/rad, 1/16 N m s/rad.

Per motor, ``LowState`` (32 bytes): ``mode`` u8, ``q`` f32, ``dq`` f32, ``ddq`` i16 (rad/s²),
``tauEst`` i16 = τ̂·256, ``q_raw`` f32, ``dq_raw`` f32, ``ddq_raw`` i16, ``temperature`` i8,
2 × u32 reserve; the IMU is 13 f32 and an i8; the battery's cell voltages are u8 × 32 mV.

The CRC is the SDK's ``crc32_core``: CRC-32 with polynomial 0x04C11DB7, initial value
0xFFFFFFFF, no reflection and no final XOR (CRC-32/MPEG-2), fed the packet as little-endian
32-bit words, most significant bit first, over the first ``len // 4 − 1`` words (608 of the 614
bytes of a LowCmd, 800 of the 807 of a LowState), stored little-endian in the last 4 bytes. The
binding sends it plain (free-dog-sdk's "encrypted" variant is not used) and rejects a LowState
whose CRC, length, head (0xFE 0xEF) or level flag (0xFF) is wrong.
"""

from __future__ import annotations

import binascii
import socket
from dataclasses import dataclass, field
from typing import Final

import numpy as np

from quadcatch.errors import WireError
from quadcatch.robot.go1_constants import JOINT_KINDS, LEGS

LOWLEVEL: Final[int] = 0xFF
HIGHLEVEL: Final[int] = 0xEE
HEAD: Final[bytes] = b"\xfe\xef"
POS_STOP_F: Final[float] = float(np.float32(2.146e9))  # PosStopF: "no position target"
VEL_STOP_F: Final[float] = 16000.0  # VelStopF: "no velocity target"
MOTOR_MODE_SERVO: Final[int] = 0x0A  # motorCmd.mode: servo (PMSM) mode
MOTOR_MODE_DAMPING: Final[int] = 0x00  # comm.h: "Damping : 0x00"
N_MOTOR_SLOTS: Final[int] = 20
TAU_SCALE: Final[int] = 256  # LowCmd.tau and LowState.tauEst [1/N m]
KP_SCALE: Final[int] = 32  # LowCmd.Kp [rad/N m]
KD_SCALE: Final[int] = 16  # LowCmd.Kd [rad/(N m s)]
CELL_VOLTAGE_SCALE_MV: Final[int] = 32

#: quadcatch joint index → the SDK's motor index (``d['FR_0'] = 0`` … ``d['RL_2'] = 11``).
SDK_MOTOR_NAMES: Final[tuple[str, ...]] = tuple(f"{leg}_{k}" for leg in LEGS for k in range(3))
SDK_MOTOR_INDEX: Final[np.ndarray] = np.array(
    [LEGS.index(leg) * 3 + k for leg in LEGS for k in range(len(JOINT_KINDS))], dtype=int
)

_HEADER = [
    ("head", "u1", 2),
    ("levelFlag", "u1"),
    ("frameReserve", "u1"),
    ("SN", "<u4", 2),
    ("version", "<u4", 2),
    ("bandWidth", "<u2"),
]
MOTOR_CMD_DTYPE: Final = np.dtype(
    [("mode", "u1"), ("q", "<f4"), ("dq", "<f4"), ("tau", "<i2"), ("Kp", "<i2"), ("Kd", "<i2"),
     ("reserve", "<u4", 3)]
)  # fmt: skip
LOW_CMD_DTYPE: Final = np.dtype(
    [*_HEADER, ("motorCmd", MOTOR_CMD_DTYPE, N_MOTOR_SLOTS), ("bms_off", "u1"),
     ("bms_reserve", "u1", 3), ("wirelessRemote", "u1", 40), ("reserve", "<u4"), ("crc", "<u4")]
)  # fmt: skip
MOTOR_STATE_DTYPE: Final = np.dtype(
    [("mode", "u1"), ("q", "<f4"), ("dq", "<f4"), ("ddq", "<i2"), ("tauEst", "<i2"),
     ("q_raw", "<f4"), ("dq_raw", "<f4"), ("ddq_raw", "<i2"), ("temperature", "i1"),
     ("reserve", "<u4", 2)]
)  # fmt: skip
IMU_DTYPE: Final = np.dtype(
    [("quaternion", "<f4", 4), ("gyroscope", "<f4", 3), ("accelerometer", "<f4", 3),
     ("rpy", "<f4", 3), ("temperature", "i1")]
)  # fmt: skip
BMS_DTYPE: Final = np.dtype(
    [("version_h", "u1"), ("version_l", "u1"), ("bms_status", "u1"), ("SOC", "u1"),
     ("current", "<i4"), ("cycle", "<u2"), ("BQ_NTC", "i1", 2), ("MCU_NTC", "i1", 2),
     ("cell_vol", "u1", 10)]
)  # fmt: skip
LOW_STATE_DTYPE: Final = np.dtype(
    [*_HEADER, ("imu", IMU_DTYPE), ("motorState", MOTOR_STATE_DTYPE, N_MOTOR_SLOTS),
     ("bms", BMS_DTYPE), ("footForce", "<i2", 4), ("footForceEst", "<i2", 4), ("tick", "<u4"),
     ("wirelessRemote", "u1", 40), ("reserve", "<u4"), ("crc", "<u4")]
)  # fmt: skip
LOW_CMD_LENGTH: Final[int] = LOW_CMD_DTYPE.itemsize  # 614
LOW_STATE_LENGTH: Final[int] = LOW_STATE_DTYPE.itemsize  # 807


def bind_udp_once(host: str, port: int = 0) -> int:
    """Bind a throwaway UDP socket to ``(host, port)`` and close it again: the port it got
    (``port``, or a free one for 0), for a link that must know a port before opening it.

    Raises:
        OSError: the port is taken (or ``host`` is not this machine's).
    """
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind((host, port))
        return int(s.getsockname()[1])
    finally:
        s.close()


_BITREV8 = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc32_core(data: bytes) -> int:
    """The SDK's CRC of a packet: CRC-32/MPEG-2 over its first ``len(data) // 4 − 1``
    little-endian 32-bit words, each fed most significant bit first.

    Computed through zlib's reflected CRC-32: an unreflected CRC of a bit stream is the
    bit-reversed reflected CRC of the bit-reversed stream, and a word fed MSB first is its
    little-endian bytes in reverse order, each bit-reversed.
    """
    n = len(data) // 4 - 1
    words = np.frombuffer(data, dtype="<u4", count=n)
    stream = words.byteswap().tobytes().translate(_BITREV8)  # each word MSB first, bits reversed
    reg = ~binascii.crc32(stream) & 0xFFFFFFFF  # zlib: init and final XOR 0xFFFFFFFF
    return int(f"{reg:032b}"[::-1], 2)


def to_fixed(x: np.ndarray | float, scale: int) -> np.ndarray:
    """``x · scale`` as the SDK puts it on the wire: truncated towards zero, low 16 bits
    (int16, wrapping like the C cast)."""
    x32 = np.asarray(x, dtype=np.float32).astype(np.float64)  # the struct holds float32
    v = np.trunc(x32 * scale).astype(np.int64)  # exact: the scales are powers of two
    return (v & 0xFFFF).astype(np.uint16).view(np.int16)


@dataclass(frozen=True)
class LowCmdPacket:
    """A decoded ``LowCmd``: the 20 motor slots in physical units (the SDK's order, FR_0 …
    RL_2 then 8 unused slots).

    Attributes:
        mode: motor modes, (20,) (0x0A servo, 0x00 damping).
        q_rad: position targets [rad] (``POS_STOP_F`` = none), (20,).
        dq_rad_s: velocity targets [rad/s] (``VEL_STOP_F`` = none), (20,).
        tau_nm: feed-forward torques [N m], (20,).
        kp_nm_rad: stiffness [N m/rad], (20,).
        kd_nms_rad: damping [N m s/rad], (20,).
        level_flag: 0xFF low level.
        reserve: the struct's last reserved word (quadcatch's loopback puts a sequence number
            there).
    """

    mode: np.ndarray
    q_rad: np.ndarray
    dq_rad_s: np.ndarray
    tau_nm: np.ndarray
    kp_nm_rad: np.ndarray
    kd_nms_rad: np.ndarray
    level_flag: int = LOWLEVEL
    reserve: int = 0

    @classmethod
    def passive(cls) -> LowCmdPacket:
        """What the SDK's ``InitCmdData`` leaves: servo mode, no targets, no gains, no torque."""
        n = N_MOTOR_SLOTS
        return cls(
            np.full(n, MOTOR_MODE_SERVO, dtype=np.uint8), np.full(n, POS_STOP_F),
            np.full(n, VEL_STOP_F), np.zeros(n), np.zeros(n), np.zeros(n),
        )  # fmt: skip


def encode_low_cmd(cmd: LowCmdPacket) -> bytes:
    """The 614 bytes the SDK's ``SetSend``/``Send`` would write for ``cmd``, CRC included."""
    a = np.zeros(1, dtype=LOW_CMD_DTYPE)[0]
    a["head"] = np.frombuffer(HEAD, dtype=np.uint8)
    a["levelFlag"] = cmd.level_flag
    m = a["motorCmd"]
    m["mode"] = cmd.mode
    m["q"] = cmd.q_rad
    m["dq"] = cmd.dq_rad_s
    m["tau"] = to_fixed(cmd.tau_nm, TAU_SCALE)
    m["Kp"] = to_fixed(cmd.kp_nm_rad, KP_SCALE)
    m["Kd"] = to_fixed(cmd.kd_nms_rad, KD_SCALE)
    a["reserve"] = cmd.reserve
    return _with_crc(a.tobytes())


def decode_low_cmd(data: bytes) -> LowCmdPacket:
    """Decode a ``LowCmd`` datagram.

    Raises:
        WireError: wrong length, head, level flag or CRC (``reason`` says which).
    """
    a = _checked(data, LOW_CMD_DTYPE, "LowCmd")
    m = a["motorCmd"]
    return LowCmdPacket(
        mode=m["mode"].copy(),
        q_rad=m["q"].astype(np.float64),
        dq_rad_s=m["dq"].astype(np.float64),
        tau_nm=m["tau"].astype(np.float64) / TAU_SCALE,
        kp_nm_rad=m["Kp"].astype(np.float64) / KP_SCALE,
        kd_nms_rad=m["Kd"].astype(np.float64) / KD_SCALE,
        level_flag=int(a["levelFlag"]),
        reserve=int(a["reserve"]),
    )


def _zeros20() -> np.ndarray:
    return np.zeros(N_MOTOR_SLOTS)


@dataclass(frozen=True)
class LowStatePacket:
    """A ``LowState`` in physical units (motor slots in the SDK's order).

    Attributes:
        q_rad, dq_rad_s, ddq_rad_s2, tau_est_nm: per motor, (20,).
        motor_mode: per motor, (20,) (0x0A servo).
        motor_temperature_c: per motor [°C], (20,).
        imu_quat_wxyz: (4,) (w, x, y, z); imu_gyro_rad_s, imu_acc_m_s2, imu_rpy_rad: (3,).
        imu_temperature_c: [°C].
        foot_force: the four foot sensors (FR, FL, RR, RL), (4,) (the real Go1 reports raw
            counts; quadcatch's simulated board reports newtons).
        tick: the board's clock [ms].
        soc_pct: battery state of charge [%].
        reserve: the struct's last reserved word (quadcatch's board echoes the sequence number
            of the last command it applied there).
    """

    q_rad: np.ndarray = field(default_factory=_zeros20)
    dq_rad_s: np.ndarray = field(default_factory=_zeros20)
    ddq_rad_s2: np.ndarray = field(default_factory=_zeros20)
    tau_est_nm: np.ndarray = field(default_factory=_zeros20)
    motor_mode: np.ndarray = field(
        default_factory=lambda: np.full(N_MOTOR_SLOTS, MOTOR_MODE_SERVO, dtype=np.uint8)
    )
    motor_temperature_c: np.ndarray = field(default_factory=_zeros20)
    imu_quat_wxyz: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    imu_gyro_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    imu_acc_m_s2: np.ndarray = field(default_factory=lambda: np.zeros(3))
    imu_rpy_rad: np.ndarray = field(default_factory=lambda: np.zeros(3))
    imu_temperature_c: int = 0
    foot_force: np.ndarray = field(default_factory=lambda: np.zeros(4))
    tick: int = 0
    soc_pct: int = 100
    reserve: int = 0


def encode_low_state(s: LowStatePacket) -> bytes:
    """The 807 bytes of a ``LowState`` datagram (what the Go1's board sends), CRC included."""
    a = np.zeros(1, dtype=LOW_STATE_DTYPE)[0]
    a["head"] = np.frombuffer(HEAD, dtype=np.uint8)
    a["levelFlag"] = LOWLEVEL
    imu = a["imu"]
    imu["quaternion"] = s.imu_quat_wxyz
    imu["gyroscope"] = s.imu_gyro_rad_s
    imu["accelerometer"] = s.imu_acc_m_s2
    imu["rpy"] = s.imu_rpy_rad
    imu["temperature"] = s.imu_temperature_c
    m = a["motorState"]
    m["mode"] = s.motor_mode
    m["q"] = s.q_rad
    m["dq"] = s.dq_rad_s
    m["ddq"] = to_fixed(s.ddq_rad_s2, 1)
    m["tauEst"] = to_fixed(s.tau_est_nm, TAU_SCALE)
    m["temperature"] = np.asarray(s.motor_temperature_c).astype(np.int8)
    a["bms"]["SOC"] = s.soc_pct
    a["footForce"] = to_fixed(s.foot_force, 1)
    a["tick"] = s.tick & 0xFFFFFFFF
    a["reserve"] = s.reserve & 0xFFFFFFFF
    return _with_crc(a.tobytes())


class LowStateWriter:
    """One ``LowState`` datagram kept from send to send, for a board that sends one every tick:
    what never changes (head, level flag, the motors' servo mode, SOC 100 %, zero ddq and
    temperatures, the 8 unused motor slots) is set once, and :meth:`encode` writes only the
    rest. Its bytes are :func:`encode_low_state`'s for the same values."""

    def __init__(self) -> None:
        a = np.zeros(1, dtype=LOW_STATE_DTYPE)
        a["head"] = np.frombuffer(HEAD, dtype=np.uint8)
        a["levelFlag"] = LOWLEVEL
        a["motorState"]["mode"] = MOTOR_MODE_SERVO
        a["bms"]["SOC"] = 100
        self._a = a
        m, imu = a["motorState"][0], a["imu"][0]  # views into the packet
        self._q, self._dq, self._tau = m["q"], m["dq"], m["tauEst"]
        self._quat, self._gyro = imu["quaternion"], imu["gyroscope"]
        self._acc, self._rpy = imu["accelerometer"], imu["rpy"]
        self._feet, self._tick, self._reserve = a["footForce"][0], a["tick"], a["reserve"]

    def encode(
        self,
        q_rad: np.ndarray,
        dq_rad_s: np.ndarray,
        tau_est_nm: np.ndarray,
        imu_quat_wxyz: np.ndarray,
        imu_gyro_rad_s: np.ndarray,
        imu_acc_m_s2: np.ndarray,
        imu_rpy_rad: np.ndarray,
        foot_force: np.ndarray,
        tick: int,
        reserve: int,
    ) -> bytes:
        """The datagram, CRC included, of the 12 joints (quadcatch's order, put in their SDK
        slots: :data:`SDK_MOTOR_INDEX`) and the rest (as in :class:`LowStatePacket`)."""
        i = SDK_MOTOR_INDEX
        self._q[i] = q_rad
        self._dq[i] = dq_rad_s
        self._tau[i] = to_fixed(tau_est_nm, TAU_SCALE)
        self._quat[:] = imu_quat_wxyz
        self._gyro[:] = imu_gyro_rad_s
        self._acc[:] = imu_acc_m_s2
        self._rpy[:] = imu_rpy_rad
        self._feet[:] = to_fixed(foot_force, 1)
        self._tick[0] = tick & 0xFFFFFFFF
        self._reserve[0] = reserve & 0xFFFFFFFF
        return _with_crc(self._a.tobytes())


def decode_low_state(data: bytes) -> LowStatePacket:
    """Decode a ``LowState`` datagram.

    Raises:
        WireError: wrong length, head, level flag or CRC.
    """
    a = _checked(data, LOW_STATE_DTYPE, "LowState")
    m, imu = a["motorState"], a["imu"]
    return LowStatePacket(
        q_rad=m["q"].astype(np.float64),
        dq_rad_s=m["dq"].astype(np.float64),
        ddq_rad_s2=m["ddq"].astype(np.float64),
        tau_est_nm=m["tauEst"].astype(np.float64) / TAU_SCALE,
        motor_mode=m["mode"].copy(),
        motor_temperature_c=m["temperature"].astype(np.float64),
        imu_quat_wxyz=imu["quaternion"].astype(np.float64),
        imu_gyro_rad_s=imu["gyroscope"].astype(np.float64),
        imu_acc_m_s2=imu["accelerometer"].astype(np.float64),
        imu_rpy_rad=imu["rpy"].astype(np.float64),
        imu_temperature_c=int(imu["temperature"]),
        foot_force=a["footForce"].astype(np.float64),
        tick=int(a["tick"]),
        soc_pct=int(a["bms"]["SOC"]),
        reserve=int(a["reserve"]),
    )


def _with_crc(body: bytes) -> bytes:
    crc = crc32_core(body)
    return body[:-4] + crc.to_bytes(4, "little")


def _checked(data: bytes, dtype: np.dtype, what: str) -> np.void:
    if len(data) != dtype.itemsize:
        raise WireError(
            "length", f"a {what} is {dtype.itemsize} bytes, this datagram has {len(data)}"
        )
    if data[:2] != HEAD:
        raise WireError("head", f"a {what} starts with fe ef, this one with {data[:2].hex()}")
    if data[2] != LOWLEVEL:
        raise WireError("level", f"a low-level {what} has levelFlag 0xff, got {data[2]:#04x}")
    got = int.from_bytes(data[-4:], "little")
    want = crc32_core(data)
    if got != want:
        raise WireError("crc", f"{what} CRC {got:#010x}, the content gives {want:#010x}")
    result: np.void = np.frombuffer(data, dtype=dtype, count=1)[0]
    return result
