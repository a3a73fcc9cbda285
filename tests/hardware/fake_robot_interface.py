"""A STAND-IN for Unitree's ``robot_interface`` binding (unitree_legged_sdk v3.8.x), for tests only.

It implements the binding's documented Python surface as ``python_wrapper/python_interface.cpp``
exposes it and ``example_py/example_position.py`` / ``example_torque.py`` use it — ``UDP(level,
local_port, ip, port)`` with ``InitCmdData``/``SetSend``/``Send``/``Recv``/``GetRecv``,
``Safety(LeggedType.Go1)`` with ``PowerProtect``/``PositionLimit``/``PositionProtect``,
``LowCmd``/``LowState``/``MotorCmd``/``MotorState``/``IMU`` with their fields (20 motor slots,
float32 values) — and records everything it is sent. It talks to no robot: state comes from a
:class:`Plant` the test attaches (e.g. the MuJoCo simulator), and ``PowerProtect`` only records
its calls (the real one may scale commands down; that is not modelled). Never used outside
``tests/``.
"""

from __future__ import annotations

import copy
import enum
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


def _f32(x: float) -> float:
    return float(np.float32(x))


class LeggedType(enum.IntEnum):
    Aliengo = 0
    A1 = 1
    Go1 = 2
    B1 = 3


class RecvEnum(enum.IntEnum):
    nonBlock = 0
    block = 1
    blockTimeout = 2


class _F32Fields:
    """Float fields stored as float32, as the C++ structs hold them."""

    _float_fields: tuple[str, ...] = ()

    def __setattr__(self, name: str, value: object) -> None:
        if name in self._float_fields:
            value = _f32(value)  # type: ignore[arg-type]
        object.__setattr__(self, name, value)


class MotorCmd(_F32Fields):
    _float_fields = ("q", "dq", "tau", "Kp", "Kd")

    def __init__(self) -> None:
        self.mode = 0
        self.q = 0.0
        self.dq = 0.0
        self.tau = 0.0
        self.Kp = 0.0
        self.Kd = 0.0
        self.reserve = [0, 0, 0]


class MotorState(_F32Fields):
    _float_fields = ("q", "dq", "ddq", "tauEst", "q_raw", "dq_raw", "ddq_raw")

    def __init__(self) -> None:
        self.mode = 0
        self.q = 0.0
        self.dq = 0.0
        self.ddq = 0.0
        self.tauEst = 0.0
        self.q_raw = 0.0
        self.dq_raw = 0.0
        self.ddq_raw = 0.0
        self.temperature = 0
        self.reserve = [0, 0]


class IMU:
    def __init__(self) -> None:
        self.quaternion = [1.0, 0.0, 0.0, 0.0]  # (w, x, y, z)
        self.gyroscope = [0.0, 0.0, 0.0]
        self.accelerometer = [0.0, 0.0, 0.0]
        self.rpy = [0.0, 0.0, 0.0]
        self.temperature = 0


class BmsCmd:
    def __init__(self) -> None:
        self.off = 0
        self.reserve = [0, 0, 0]


class BmsState:
    def __init__(self) -> None:
        self.version_h = 0
        self.version_l = 0
        self.bms_status = 0
        self.SOC = 100
        self.current = 0
        self.cycle = 0
        self.BQ_NTC = [0, 0]
        self.MCU_NTC = [0, 0]
        self.cell_vol = [0] * 10


class LowCmd:
    def __init__(self) -> None:
        self.head = [0, 0]
        self.levelFlag = 0
        self.frameReserve = 0
        self.SN = [0, 0]
        self.version = [0, 0]
        self.bandWidth = 0
        self.motorCmd = [MotorCmd() for _ in range(20)]
        self.bms = BmsCmd()
        self.wirelessRemote = [0] * 40
        self.reserve = 0
        self.crc = 0


class LowState:
    def __init__(self) -> None:
        self.head = [0, 0]
        self.levelFlag = 0
        self.frameReserve = 0
        self.SN = [0, 0]
        self.version = [0, 0]
        self.bandWidth = 0
        self.imu = IMU()
        self.motorState = [MotorState() for _ in range(20)]
        self.bms = BmsState()
        self.footForce = [0, 0, 0, 0]
        self.footForceEst = [0, 0, 0, 0]
        self.tick = 0
        self.wirelessRemote = [0] * 40
        self.reserve = 0
        self.crc = 0


class Plant(Protocol):
    """What stands behind the stand-in's UDP link in a test."""

    def apply(self, cmd: LowCmd) -> None:
        """A LowCmd arrived (a copy)."""

    def read(self, state: LowState) -> None:
        """Fill the robot's answer in ``state`` (one control period passed)."""


@dataclass
class Record:
    """Everything the stand-in was asked to do, in order."""

    calls: list[str] = field(default_factory=list)
    sent: list[LowCmd] = field(default_factory=list)
    power_protect: list[int] = field(default_factory=list)  # the factor of each call


class UDP:
    """``UDP(level, localPort, targetIP, targetPort)`` of the binding."""

    plant: Plant | None = None
    instances: list[UDP] = []  # noqa: RUF012 - the tests read the links made

    def __init__(self, level: int, local_port: int, target_ip: str, target_port: int) -> None:
        self.level = level
        self.local_port = local_port
        self.target_ip = target_ip
        self.target_port = target_port
        self.record = Record()
        self._to_send: LowCmd | None = None
        self._received = LowState()
        UDP.instances.append(self)

    def InitCmdData(self, cmd: LowCmd) -> None:
        self.record.calls.append("InitCmdData")
        cmd.levelFlag = self.level
        cmd.head = [0xFE, 0xEF]

    def SetSend(self, cmd: LowCmd) -> int:
        self.record.calls.append("SetSend")
        self._to_send = copy.deepcopy(cmd)
        return 0

    def Send(self) -> int:
        self.record.calls.append("Send")
        if self._to_send is None:
            raise RuntimeError("stand-in UDP: Send() before SetSend()")
        self.record.sent.append(self._to_send)
        if UDP.plant is not None:
            UDP.plant.apply(copy.deepcopy(self._to_send))
        return 0

    def Recv(self) -> int:
        self.record.calls.append("Recv")
        if UDP.plant is not None:
            UDP.plant.read(self._received)
        return 0

    def GetRecv(self, state: LowState) -> None:
        self.record.calls.append("GetRecv")
        for name, value in vars(copy.deepcopy(self._received)).items():
            setattr(state, name, value)


class Safety:
    """``Safety(LeggedType)``: records calls; the real PowerProtect's scaling is not modelled."""

    instances: list[Safety] = []  # noqa: RUF012

    def __init__(self, legged_type: LeggedType) -> None:
        self.legged_type = legged_type
        self.calls: list[tuple[str, int | float]] = []
        Safety.instances.append(self)

    def PowerProtect(self, cmd: LowCmd, state: LowState, factor: int) -> int:
        if not 1 <= factor <= 10:
            raise ValueError("PowerProtect factor should be 1~10")
        self.calls.append(("PowerProtect", factor))
        for udp in UDP.instances:  # one log of the call order, kept on the link
            udp.record.calls.append("PowerProtect")
            udp.record.power_protect.append(factor)
        return 0

    def PositionLimit(self, cmd: LowCmd) -> None:
        self.calls.append(("PositionLimit", 0))

    def PositionProtect(self, cmd: LowCmd, state: LowState, limit: float = 0.087) -> int:
        self.calls.append(("PositionProtect", limit))
        return 0


def reset() -> None:
    """Forget every link, safety object and plant (between tests)."""
    UDP.plant = None
    UDP.instances.clear()
    Safety.instances.clear()
