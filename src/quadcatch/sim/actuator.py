"""The actuator model between a controller's :class:`~quadcatch.robot.interface.JointCommand` and
the simulated joints: command delay, motor-side PD, torque clamping, first-order torque lag.

How a command becomes a joint torque on the real Go1, and what this model assumes:

1. The controller sends a per-motor command (q_des, dq_des, kp, kd, tau_ff) over UDP to the
   Go1's motor-control board at 1 kHz (Unitree ``unitree_legged_sdk`` low-level mode); the board
   forwards it to the motor drivers over RS-485. **ASSUMPTION** (no published measurement):
   the command takes effect ``delay_s = 2 ms`` after it is sent — one 1 kHz UDP cycle plus one
   driver update cycle.
2. The motor driver evaluates ``τ = kp (q_des − q) + kd (dq_des − dq) + tau_ff`` with its own,
   fresh encoder reading (the SDK documents this form), here at every physics step, so the PD
   loop itself is *not* delayed — only the command is.
3. The torque is clamped to the joint-side limits 23.7 / 23.7 / 35.55 N m [U].
4. The motor does not produce torque instantly (current-loop bandwidth, winding inductance,
   gearbox compliance). **ASSUMPTION**: a first-order lag ``τ̇ = (τ_cmd − τ) / lag_tau_s`` with
   ``lag_tau_s = 3 ms`` (≈ 53 Hz torque bandwidth), discretised exactly per physics step,
   ``α = 1 − exp(−dt / lag_tau_s)``. The seed paper's real robot needed ``t_thresh = 0.15 s``
   while an ideal simulated actuator closes the feet in ≈ 70 ms (the early feasibility study);
   both numbers are configurable so that catch timing can be studied against them.

``delay_s = 0`` and ``lag_tau_s = 0`` give an ideal torque source with the motor-side PD.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import ACTUATOR_DELAY_S
from quadcatch.robot.go1_constants import N_JOINTS, TORQUE_LIMITS_NM
from quadcatch.robot.interface import JointCommand

DEFAULT_DELAY_S = ACTUATOR_DELAY_S  # ASSUMPTION, see module docstring
DEFAULT_LAG_TAU_S = 0.003  # ASSUMPTION, see module docstring


@dataclass(frozen=True)
class ActuatorConfig:
    """Actuator model parameters.

    Attributes:
        delay_s: command transport delay [s]; must be a whole number of physics steps.
        lag_tau_s: first-order torque-response time constant [s]; 0 = instantaneous.
        torque_scale: multiplies the torque limits (1 = the Go1's limits [U]; < 1 derates).
    """

    delay_s: float = DEFAULT_DELAY_S
    lag_tau_s: float = DEFAULT_LAG_TAU_S
    torque_scale: float = 1.0

    def __post_init__(self) -> None:
        require_non_negative("ActuatorConfig.delay_s", self.delay_s)
        require_non_negative("ActuatorConfig.lag_tau_s", self.lag_tau_s)
        require_positive("ActuatorConfig.torque_scale", self.torque_scale)
        require(
            math.isfinite(self.delay_s + self.lag_tau_s), "ActuatorConfig values must be finite"
        )


def delay_steps(delay_s: float, sim_dt_s: float) -> int:
    """The delay as a whole number of physics steps, or a :class:`ConfigError` if it is not."""
    n = delay_s / sim_dt_s
    k = round(n)
    require(
        abs(n - k) < 1e-6,
        f"ActuatorConfig.delay_s = {delay_s} s is not a whole number of physics steps of "
        f"{sim_dt_s} s; use a multiple of sim_dt_s",
    )
    return k


class ActuatorModel:
    """Delay line + motor-side PD + clamp + first-order lag for the 12 joints.

    Usage per physics step: :meth:`send` the command at control ticks, then call
    :meth:`torque` once per physics step with the current joint state; it advances the delay line
    by one step and returns the torque the motors apply [N m].
    """

    def __init__(self, cfg: ActuatorConfig, sim_dt_s: float):
        require_positive("sim_dt_s", sim_dt_s)
        self.cfg = cfg
        self.sim_dt_s = sim_dt_s
        self.delay_steps = delay_steps(cfg.delay_s, sim_dt_s)
        self.alpha = 1.0 if cfg.lag_tau_s == 0 else -math.expm1(-sim_dt_s / cfg.lag_tau_s)
        self._ideal = self.alpha == 1.0
        self.limit_nm = TORQUE_LIMITS_NM * cfg.torque_scale
        self._neg_limit_nm = -self.limit_nm
        self._limits_l = list(zip(self.limit_nm.tolist(), self._neg_limit_nm.tolist(), strict=True))
        self._pending: deque[tuple[int, np.ndarray]] = deque()
        self._active = np.zeros((5, N_JOINTS))  # q_des, dq_des, kp, kd, tau_ff
        self._tau = np.zeros(N_JOINTS)  # the lag state as an array (applied_nm), kept in sync
        self._tau_l = [0.0] * N_JOINTS  # ... with these floats, which torque_floats advances
        self._tau_stale = False
        self._step = 0
        self._rows_of: np.ndarray | None = None  # the command _rows are made of
        self._rows: list[list[float]] = []
        self._schedule_cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @staticmethod
    def _pack(cmd: JointCommand) -> np.ndarray:
        return np.array(
            [cmd.q_des_rad, cmd.dq_des_rad_s, cmd.kp_nm_rad, cmd.kd_nms_rad, cmd.tau_ff_nm]
        )

    def reset(
        self,
        initial: JointCommand | None = None,
        q_rad: np.ndarray | None = None,
        dq_rad_s: np.ndarray | None = None,
    ) -> None:
        """Empty the delay line. With ``initial`` (and the joint state), the motors start as if
        that command had been applied for a long time: active command = ``initial`` and the lag
        state at its steady torque; otherwise zero torque."""
        self._pending.clear()
        self._step = 0
        self._rows_of = None
        self._schedule_cache = None  # (reset writes the active command in place)
        self._tau_stale = False
        if initial is None:
            self._active[:] = 0.0
            self._tau[:] = 0.0
            self._tau_l = self._tau.tolist()
            return
        self._active[:] = self._pack(initial)
        q = np.zeros(N_JOINTS) if q_rad is None else q_rad
        dq = np.zeros(N_JOINTS) if dq_rad_s is None else dq_rad_s
        self._tau[:] = np.clip(initial.torque_at(q, dq), self._neg_limit_nm, self.limit_nm)
        self._tau_l = self._tau.tolist()

    def send(self, cmd: JointCommand) -> None:
        """Queue ``cmd``; it becomes active ``delay_steps`` physics steps from now."""
        packed = self._pack(cmd)
        if self.delay_steps == 0:
            self._active = packed
        else:
            self._pending.append((self._step + self.delay_steps, packed))

    def torque(self, q_rad: np.ndarray, dq_rad_s: np.ndarray) -> np.ndarray:
        """Advance one physics step and return the applied joint torques [N m] (a view that the
        next call overwrites; copy it to keep it)."""
        self.torque_floats(q_rad, dq_rad_s)
        return self.applied_nm

    def torque_floats(self, q_rad: np.ndarray, dq_rad_s: np.ndarray) -> list[float]:
        """:meth:`torque` as 12 Python floats (the world's per-physics-step call; the list is
        the model's state: do not change it).

        Joint by joint, the operations numpy did on the 12-vectors in the same order —
        ``(q_des − q)·kp + (dq_des − dq)·kd + tau_ff``, clamped to the limits (NaN passes as
        ``minimum``/``maximum`` pass it), then ``τ + (τ_cmd − τ)·α`` — so the same bits; a
        dozen float operations per joint cost less than nine numpy calls on 12 values.
        """
        pending = self._pending
        step = self._step
        while pending and pending[0][0] <= step:
            self._active = pending.popleft()[1]
        self._step = step + 1
        a = self._active
        if a is not self._rows_of:  # the five rows as floats, made once per command
            self._rows = a.tolist()
            self._rows_of = a
        q_des, dq_des, kp, kd, tau_ff = self._rows
        # per joint: x = q_des, y = q, k = kp, u = dq_des, w = dq, d = kd, f = tau_ff, the
        # limits (hi, lo) and t = the lag state; one comprehension (a second pass costs more)
        rows = zip(
            q_des, q_rad.tolist(), kp, dq_des, dq_rad_s.tolist(), kd, tau_ff, self._limits_l,
            self._tau_l, strict=True,
        )  # fmt: skip
        if self._ideal:
            cmd = [
                hi if (c := (x - y) * k + (u - w) * d + f) > hi else lo if c < lo else c
                for x, y, k, u, w, d, f, (hi, lo), _ in rows
            ]
        else:
            alpha = self.alpha
            cmd = [
                t
                + ((hi if (c := (x - y) * k + (u - w) * d + f) > hi else lo if c < lo else c) - t)
                * alpha
                for x, y, k, u, w, d, f, (hi, lo), t in rows
            ]
        self._tau_l = cmd
        self._tau_stale = True
        return cmd

    def schedule(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The commands active during the next ``n`` physics steps, as (cmds (k, 5, 12),
        starts (k,)) — each from its start index on — and the delay line advanced by ``n``
        steps, as ``n`` calls of :meth:`torque_floats` would (the compiled tick's input,
        :mod:`quadcatch.sim.compiled_tick`; it then advances the lag state in
        :meth:`lag_state`)."""
        pending = self._pending
        step = self._step
        while pending and pending[0][0] <= step:
            self._active = pending.popleft()[1]
        cmds, starts = [self._active], [0]
        for i in range(1, n):
            while pending and pending[0][0] <= step + i:
                self._active = pending.popleft()[1]
                if starts[-1] == i:
                    cmds[-1] = self._active
                else:
                    cmds.append(self._active)
                    starts.append(i)
        self._step = step + n
        if len(cmds) == 1:
            cached = self._schedule_cache
            if cached is None or cached[0] is not cmds[0]:
                cached = (cmds[0], cmds[0][None].copy(), np.zeros(1, dtype=np.int64))
                self._schedule_cache = cached
            return cached[1], cached[2]
        return np.array(cmds), np.array(starts, dtype=np.int64)

    def lag_state(self) -> np.ndarray:
        """The lag state as the array a compiled step advances in place; call
        :meth:`lag_state_changed` after it did."""
        if self._tau_stale:
            self._tau[:] = self._tau_l
            self._tau_stale = False
        return self._tau

    def lag_state_changed(self) -> None:
        """The array of :meth:`lag_state` was advanced: the floats follow it."""
        self._tau_l = self._tau.tolist()

    @property
    def applied_nm(self) -> np.ndarray:
        """The torque of the last step [N m] (what the motors report as their estimate)."""
        if self._tau_stale:
            self._tau[:] = self._tau_l
            self._tau_stale = False
        return self._tau

    @property
    def active_command(self) -> np.ndarray:
        """The command the motors execute now, (5, 12): q_des, dq_des, kp, kd, tau_ff."""
        return self._active
