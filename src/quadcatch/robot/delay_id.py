"""Identify the actuators' command latency from the robot's own response: a torque step on one
front joint, the joint velocity it produces, and a fit of the first milliseconds.

The model (the one :mod:`quadcatch.sim.actuator` simulates, and the simplest that explains a
motor driver: a dead time, then a first-order torque rise)::

    τ(t) = Δτ (1 − exp(−(t − d)/τ_lag))      for t > d, else 0
    Δq̇(t) = g ∫τ/Δτ = g [s − τ_lag (1 − exp(−s/τ_lag))],   s = max(t − d, 0)

with ``d`` the dead time [s], ``τ_lag`` the torque time constant [s] and ``g`` the joint's
acceleration per unit step [rad/s²] (Δτ over the leg's inertia about the joint). Over the first
≈ 20 ms the leg has barely moved, so the hold's PD, gravity and the velocity damping add
little; their slow part is removed as a straight line fitted to the velocity before the step.
``t`` is counted from the time of the latest state when the step was commanded, on the states'
own clock (:attr:`RobotState.t_s`: the simulation's time, or when the host received the state
from a real robot; ``command`` then ``step``: the first state after the command is at
``t ≈ dt``), so ``d`` is everything between the controller's command and
the joint's response — transport, driver, sampling — which is what a closing rule must lead by.

The fit: a grid over (d, τ_lag) with ``g`` in closed form (the model is linear in it), refined
with :func:`scipy.optimize.least_squares`. The leg itself loses velocity to the joint's
damping and friction (a mechanical time constant ``T_m = I/b`` of ≈ 20 ms on the simulated Go1),
so the fitted velocity is that of a first-order leg driven by the first-order torque. The two
time constants enter the response symmetrically; the smaller is taken as the motor's. The
closing rule needs one number, the *effective latency* ``d + τ_lag`` (the time at which a
first-order response's ramp extrapolates to zero).

The probe (:func:`run_delay_probe`) drives any :class:`~quadcatch.robot.interface.Robot` — the
simulated one and a real Go1 behind the safety layer alike — with the kneeling hold plus pulses
of ±Δτ on one front joint, so the leg returns between pulses. During a pulse the stepped joint
is a pure torque source (the hold's PD gains on it are zero, the hold's feed-forward kept): the
motor-side damping would otherwise bend the ramp within a few milliseconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from quadcatch.config import require, require_positive
from quadcatch.errors import DataError
from quadcatch.robot.go1_constants import FRONT_LEGS, JOINT_NAMES, TORQUE_LIMITS_NM
from quadcatch.robot.interface import JointCommand, Robot, RobotState

#: The effective latency ``d + τ_lag`` [s] this probe identifies on the simulated Go1 with the
#: modelled actuator (2 ms command delay, 3 ms torque lag: :mod:`quadcatch.sim.actuator`) — the
#: actuator every shipped closing threshold was tuned with. A robot whose identified latency
#: exceeds it by Δ must close Δ earlier; ``tests/robot/test_delay_id.py`` re-identifies it on the
#: simulator and checks this value.
REFERENCE_LATENCY_S: float = 0.0039


@dataclass(frozen=True)
class DelayProbeConfig:
    """The probe's excitation and fit.

    Attributes:
        joint: the front joint stepped (``FR_hip_joint`` … ``FL_calf_joint``).
        torque_step_nm: the step added to the hold's torque [N m]; pulses alternate in sign.
        pulse_s: how long each step is held [s] (the fit reads the first ``fit_window_s``).
        rest_s: hold-only time before each pulse, for the leg to settle [s].
        pulses: how many pulses are averaged.
        fit_window_s: the part of each response that is fitted, from the command [s].
        baseline_s: the velocity before the command that gives the baseline [s].
        max_delay_s: the largest dead time searched [s].
        max_lag_s: the largest torque time constant searched [s].
    """

    joint: str = "FL_hip_joint"
    torque_step_nm: float = 4.0
    pulse_s: float = 0.06
    rest_s: float = 0.4
    pulses: int = 6
    fit_window_s: float = 0.06
    baseline_s: float = 0.02
    max_delay_s: float = 0.06
    max_lag_s: float = 0.03

    def __post_init__(self) -> None:
        front = [n for n in JOINT_NAMES if n[:2] in FRONT_LEGS]
        require(
            self.joint in front, f"joint must be a front joint, one of {front}, got {self.joint!r}"
        )
        limit = float(TORQUE_LIMITS_NM[JOINT_NAMES.index(self.joint)])
        require(
            0.0 < self.torque_step_nm <= 0.5 * limit,
            f"torque_step_nm must be in (0, {0.5 * limit:g}] N m (half the joint's limit), got "
            f"{self.torque_step_nm!r}",
        )
        for name in ("pulse_s", "rest_s", "fit_window_s", "baseline_s", "max_delay_s", "max_lag_s"):
            require_positive(name, getattr(self, name))
        require(self.pulses >= 1, f"pulses must be ≥ 1, got {self.pulses!r}")
        require(
            self.fit_window_s <= self.pulse_s,
            f"fit_window_s ({self.fit_window_s}) must not exceed pulse_s ({self.pulse_s})",
        )

    @property
    def joint_index(self) -> int:
        return JOINT_NAMES.index(self.joint)


@dataclass(frozen=True)
class DelayFit:
    """The identified response.

    Attributes:
        delay_s: dead time d from the command to the first torque [s].
        lag_tau_s: first-order torque time constant τ_lag [s].
        gain_rad_s3: joint acceleration per unit step g [rad/s²] (sign of the step removed).
        rms_rad_s: RMS residual of the fit [rad/s].
        n_samples: samples fitted.
        mech_tau_s: the leg's mechanical time constant T_m = I / b [s] (∞: no velocity-
            proportional loss seen).
    """

    delay_s: float
    lag_tau_s: float
    gain_rad_s3: float
    rms_rad_s: float
    n_samples: int
    mech_tau_s: float = math.inf

    @property
    def latency_s(self) -> float:
        """The effective latency d + τ_lag [s] (where the response's ramp starts)."""
        return self.delay_s + self.lag_tau_s

    def to_dict(self) -> dict[str, float | int | None]:
        return {
            "delay_s": self.delay_s,
            "lag_tau_s": self.lag_tau_s,
            "latency_s": self.latency_s,
            "gain_rad_s3": self.gain_rad_s3,
            "rms_rad_s": self.rms_rad_s,
            "n_samples": self.n_samples,
            "mech_tau_s": self.mech_tau_s if math.isfinite(self.mech_tau_s) else None,
        }


def step_response(
    t_s: np.ndarray,
    delay_s: float,
    lag_tau_s: float,
    gain: float,
    mech_tau_s: float = math.inf,
) -> np.ndarray:
    """Δq̇(t) of the model (module docstring) [rad/s] at times ``t_s`` after the command [s]:
    ``ẏ = g u(s) − y / T_m`` with ``u = 1 − exp(−s/τ_lag)``, ``s = max(t − d, 0)``, y(0) = 0::

        y = g [T_m (1 − e^{−s/T_m}) − (e^{−s/τ_lag} − e^{−s/T_m}) / (1/T_m − 1/τ_lag)]

    (``T_m = ∞``: ``g [s − τ_lag (1 − e^{−s/τ_lag})]``; ``τ_lag = 0``:
    ``g T_m (1 − e^{−s/T_m})``)."""
    s = np.maximum(np.asarray(t_s, dtype=float) - delay_s, 0.0)
    result: np.ndarray = gain * _unit_response(s, lag_tau_s, mech_tau_s)
    return result


def _unit_response(s: np.ndarray, lag: float, tm: float) -> np.ndarray:
    if not math.isfinite(tm):
        return s if lag <= 0.0 else s - lag * -np.expm1(-s / lag)
    ramp_m = tm * -np.expm1(-s / tm)
    if lag <= 0.0:
        first_order: np.ndarray = ramp_m
        return first_order
    if abs(tm - lag) < 1e-6 * max(tm, lag):
        # the double root τ_lag = T_m = T: y = g [T (1 − e^{−s/T}) − s e^{−s/T}]
        double_root: np.ndarray = ramp_m - s * np.exp(-s / tm)
        return double_root
    return _two_pole(s, lag, tm)


def _two_pole(s: np.ndarray, lag: float | np.ndarray, tm: float | np.ndarray) -> np.ndarray:
    """The general case (τ_lag ≠ T_m, both finite and positive), broadcasting over arrays of
    time constants: ``T_m (1 − e^{−s/T_m}) − (e^{−s/τ} − e^{−s/T_m}) / (1/T_m − 1/τ)``."""
    result: np.ndarray = tm * -np.expm1(-s / tm) - (np.exp(-s / lag) - np.exp(-s / tm)) / (
        1.0 / tm - 1.0 / lag
    )
    return result


def fit_step_response(
    t_s: np.ndarray,
    dq_rad_s: np.ndarray,
    *,
    max_delay_s: float = 0.06,
    max_lag_s: float = 0.03,
    grid_s: float = 5e-4,
) -> DelayFit:
    """Fit the model to a baseline-removed velocity response (signed so that it rises).

    A grid over (d, τ_lag, T_m) with g in closed form (the model is linear in g), refined with
    :func:`scipy.optimize.least_squares` over all four.

    Args:
        t_s: sample times after the command [s] (N,).
        dq_rad_s: the joint velocity minus its baseline [rad/s] (N,), stacked over pulses if
            several (times repeat).
        max_delay_s, max_lag_s: the search box [s].
        grid_s: the step of the coarse grid over d and τ_lag [s].

    Raises:
        DataError: too few or non-finite samples, or no response (the joint did not move: a
            robot that sends nothing, a dry run, a joint at its stop).
    """
    t = np.asarray(t_s, dtype=float).ravel()
    y = np.asarray(dq_rad_s, dtype=float).ravel()
    if t.shape != y.shape or t.size < 6 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise DataError(
            f"the step response needs ≥ 6 finite (time, velocity) samples of equal count, got "
            f"{t.size} times and {y.size} velocities"
        )
    # the grid avoids the formula's special cases (τ_lag = 0, T_m = ∞, τ_lag = T_m): lags sit
    # half a step off zero and off the T_m values; the refinement reaches the boundaries
    lags = np.arange(0.5 * grid_s, max_lag_s, grid_s)[:, None, None]
    mechs = np.array([0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32, 0.64])[None, :, None]
    yy = float(y @ y)
    best = (math.inf, 0.0, 0.0, math.inf, 0.0)
    for d in np.arange(0.0, max_delay_s + 0.5 * grid_s, grid_s):
        s = np.maximum(t - d, 0.0)[None, None, :]
        B = _two_pole(s, lags, mechs)  # (lags, mechs, N): every pair at once
        bb = np.einsum("ijk,ijk->ij", B, B)
        by = B @ y
        ok = (bb > 0.0) & (by > 0.0)
        if not np.any(ok):
            continue
        sse_grid = np.where(ok, yy - by * by / np.where(ok, bb, 1.0), np.inf)
        i, k = np.unravel_index(int(np.argmin(sse_grid)), sse_grid.shape)
        if float(sse_grid[i, k]) < best[0]:
            g = float(by[i, k] / bb[i, k])
            best = (float(sse_grid[i, k]), float(d), float(lags[i, 0, 0]), float(mechs[0, k, 0]), g)
    sse, d0, lag0, tm0, g0 = best
    if not math.isfinite(sse) or g0 <= 0.0:
        raise DataError(
            "no response to the torque step: the joint's velocity did not rise after the command "
            "(a robot in a dry run or not powered, or a joint held at a stop); check that the "
            "commands reach the motors"
        )
    noise = math.sqrt(max(sse, 0.0) / t.size)
    rise = float(np.max(y))
    if rise < 5.0 * noise:
        raise DataError(
            f"the response ({rise:.3g} rad/s) is not above the noise ({noise:.3g} rad/s): raise "
            "torque_step_nm or average more pulses"
        )

    # refine in (d, τ_lag, 1/T_m, g): the rate 1/T_m is smooth through T_m = ∞
    def resid(x: np.ndarray) -> np.ndarray:
        tm = math.inf if x[2] <= 0.0 else 1.0 / float(x[2])
        result: np.ndarray = step_response(t, float(x[0]), float(x[1]), float(x[3]), tm) - y
        return result

    lo = np.array([0.0, 0.0, 0.0, 0.0])
    hi = np.array([max_delay_s, max_lag_s, 1000.0, np.inf])
    x0 = np.array([d0, lag0, 0.0 if not math.isfinite(tm0) else 1.0 / tm0, g0])
    x0 = np.minimum(np.maximum(x0, lo), np.where(np.isfinite(hi), hi, x0))
    sol = least_squares(resid, x0, bounds=(lo, hi), x_scale=[1e-3, 1e-3, 10.0, max(g0, 1e-9)])
    d, lag, rate, g = (float(v) for v in sol.x)
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    if rms > noise:  # the refinement may only improve on the grid's best
        d, lag, rate, g, rms = d0, lag0, (0.0 if not math.isfinite(tm0) else 1 / tm0), g0, noise
    tm = math.inf if rate <= 0.0 else 1.0 / rate
    if lag > tm:
        # y / (g T_m) is symmetric in τ_lag and T_m (the transfer function g T_m /
        # (s (τ_lag s + 1)(T_m s + 1))): the data cannot say which pole is the motor's. The
        # motor's torque loop is the faster one (a current loop of ~ms against a leg's I / b of
        # tens of ms), so the smaller time constant is taken as the lag, g rescaled to match.
        lag, tm, g = tm, lag, g * tm / lag
    return DelayFit(d, lag, g, rms, int(t.size), tm)


@dataclass(frozen=True)
class DelayProbeRecord:
    """What the probe measured: per pulse, the times after the command [s], the signed,
    baseline-removed velocity [rad/s], and the sign of the step."""

    t_s: tuple[np.ndarray, ...]
    dq_rad_s: tuple[np.ndarray, ...]
    signs: tuple[float, ...]
    control_dt_s: float


def run_delay_probe(
    robot: Robot,
    hold_command: Callable[[RobotState], JointCommand],
    cfg: DelayProbeConfig | None = None,
) -> DelayProbeRecord:
    """Drive ``robot`` with its kneeling hold plus ``cfg.pulses`` alternating torque pulses on
    ``cfg.joint`` and record the joint's velocity around each (the robot must already be in
    the kneeling pose and, on hardware, armed). Returns the responses for
    :func:`fit_step_response`; nothing else is commanded."""
    cfg = cfg or DelayProbeConfig()
    dt = float(robot.control_dt_s)
    j = cfg.joint_index
    n_rest = max(1, round(cfg.rest_s / dt))
    n_pulse = max(1, round(cfg.pulse_s / dt))
    n_base = max(2, min(n_rest, round(cfg.baseline_s / dt)))
    times, resp, signs = [], [], []
    state = robot.state()
    for k in range(cfg.pulses):
        sign = 1.0 if k % 2 == 0 else -1.0
        before: list[tuple[float, float]] = []
        for _ in range(n_rest):
            robot.command(hold_command(state))
            state = robot.step()
            before.append((float(state.t_s), float(state.dq_rad_s[j])))
        t_cmd = float(state.t_s)  # the step is commanded at the latest state's time
        after: list[tuple[float, float]] = []
        for _ in range(n_pulse):
            hold = hold_command(state)
            tau = np.array(hold.tau_ff_nm, dtype=float)
            tau[j] += sign * cfg.torque_step_nm
            kp = np.array(hold.kp_nm_rad, dtype=float)
            kd = np.array(hold.kd_nms_rad, dtype=float)
            kp[j] = kd[j] = 0.0  # the stepped joint free of the hold's PD: a clean ramp
            robot.command(JointCommand(hold.q_des_rad, hold.dq_des_rad_s, kp, kd, tau))
            state = robot.step()
            after.append((float(state.t_s), float(state.dq_rad_s[j])))
        # times from the states' own clock (exact in simulation; on hardware what the host
        # received when, so that a late or repeated state does not bend the ramp)
        tb, vb = (np.array(c) for c in zip(*before[-n_base:], strict=True))
        base = np.polyfit(tb - t_cmd, vb, 1)
        ta_all, va = (np.array(c) for c in zip(*after, strict=True))
        ta = ta_all - t_cmd
        keep = ta <= cfg.fit_window_s + 0.5 * dt
        ta = ta[keep]
        y = sign * (va[keep] - np.polyval(base, ta))
        times.append(ta)
        resp.append(y)
        signs.append(sign)
    for _ in range(n_rest):  # leave the leg settled in the hold
        robot.command(hold_command(state))
        state = robot.step()
    return DelayProbeRecord(tuple(times), tuple(resp), tuple(signs), dt)


def identify_delay(record: DelayProbeRecord, cfg: DelayProbeConfig | None = None) -> DelayFit:
    """The fit of every pulse's response together (:func:`fit_step_response`)."""
    cfg = cfg or DelayProbeConfig()
    return fit_step_response(
        np.concatenate(record.t_s),
        np.concatenate(record.dq_rad_s),
        max_delay_s=cfg.max_delay_s,
        max_lag_s=cfg.max_lag_s,
    )


def delay_compensation_s(fit: DelayFit, reference_latency_s: float = REFERENCE_LATENCY_S) -> float:
    """How much earlier than tuned the closing rule must fire on the identified robot [s]:
    its effective latency minus the one the thresholds were tuned with (may be negative)."""
    return float(fit.latency_s - reference_latency_s)


def per_pulse_fits(record: DelayProbeRecord, cfg: DelayProbeConfig | None = None) -> list[DelayFit]:
    """One fit per pulse (the spread says how repeatable the identification is)."""
    cfg = cfg or DelayProbeConfig()
    return [
        fit_step_response(t, y, max_delay_s=cfg.max_delay_s, max_lag_s=cfg.max_lag_s)
        for t, y in zip(record.t_s, record.dq_rad_s, strict=True)
    ]


def summarize(fits: Sequence[DelayFit]) -> dict[str, float]:
    """Median and spread (max − min) of the latencies of several fits [s]."""
    lat = np.array([f.latency_s for f in fits])
    return {"latency_median_s": float(np.median(lat)), "latency_spread_s": float(np.ptp(lat))}
