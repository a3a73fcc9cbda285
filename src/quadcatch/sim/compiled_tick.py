"""The compiled physics tick: a control tick's ``n_substeps`` physics steps through the actuator
model in one numba-compiled call, ``mj_step`` called from it through MuJoCo's C library.

The reference path (:meth:`quadcatch.sim.world.World.step_control` with ``tick_path =
"reference"``) is a Python loop: per physics step the actuator model in Python floats
(:meth:`~quadcatch.sim.actuator.ActuatorModel.torque_floats`), the torques written to
``data.ctrl``, ``mujoco.mj_step``. This module does the same operations in the same order per
joint —

    c = (q_des − q)·kp + (dq_des − dq)·kd + tau_ff,  c ← hi if c > hi, lo if c < lo, else c,
    τ ← τ + (c − τ)·α   (α = 1: τ = c)

— in compiled code (no fast-math: IEEE operations one by one, so the same bits), reading the
joint state from ``data.qpos``/``data.qvel`` views that ``mj_step`` updates in place. The delay
line stays in Python (:meth:`~quadcatch.sim.actuator.ActuatorModel.schedule`): it hands the
kernel the commands active during the tick and the substeps at which each starts.

Why numba: the work per call is a dozen float operations per joint and one C call, where the
Python around them cost more than the physics; numba compiles it once (cached on disk,
``cache=True``; :mod:`quadcatch.sim.tick_kernel`, loaded when a world is built, :func:`warm_up`)
from a wheel on PyPI — no compiler step for a user — and its absence only costs
speed (``available()`` is False and the world runs the reference path, recorded as such).

What it does not do: MuJoCo's Python binding turns a MuJoCo *error* (``mju_error``, e.g. an
invalid model) into a Python exception; called from here such an error aborts the process.
Warnings (``data.warning``: contact buffer full, bad qacc) are recorded as by the binding.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from quadcatch.errors import ConfigError

if TYPE_CHECKING:
    import mujoco

#: the tick paths a world can run: the compiled one, the Python reference
TICK_PATHS: tuple[str, ...] = ("compiled", "reference")


@functools.lru_cache(maxsize=1)
def _mj_step_address() -> int | None:
    """The address of ``mj_step`` in the MuJoCo library the Python package ships (``None``
    when it cannot be found)."""
    import mujoco

    if not hasattr(mujoco.MjData, "_address"):  # the bindings expose the structs' addresses
        return None
    here = os.path.dirname(mujoco.__file__)
    names = [
        *glob.glob(os.path.join(here, "libmujoco.so*")),
        *glob.glob(os.path.join(here, "libmujoco*.dylib")),
    ]
    names += glob.glob(os.path.join(here, "mujoco.dll"))
    for name in names:
        try:
            lib = ctypes.CDLL(name)
        except OSError:
            continue
        fn = getattr(lib, "mj_step", None)
        if fn is not None:
            return ctypes.cast(fn, ctypes.c_void_p).value
    return None


@functools.lru_cache(maxsize=1)
def _kernel() -> Callable[..., None] | None:
    """The compiled substep loop (:func:`quadcatch.sim.tick_kernel.run_kernel`; numba caches its
    machine code on disk), or ``None`` without numba; imported at first use, so that importing
    the simulator does not import numba."""
    try:
        from quadcatch.sim import tick_kernel
    except ImportError:
        return None
    result: Callable[..., None] = tick_kernel.run_kernel
    return result


def available() -> bool:
    """Whether the compiled tick can run here (numba importable, MuJoCo's library found)."""
    return _kernel() is not None and _mj_step_address() is not None


def resolve_tick_path(requested: str) -> str:
    """The path a world runs for ``requested`` (``"compiled"`` falls back to ``"reference"``
    where it is not :func:`available`)."""
    if requested not in TICK_PATHS:
        raise ConfigError(f"tick_path must be one of {', '.join(TICK_PATHS)}, got {requested!r}")
    return "compiled" if requested == "compiled" and available() else "reference"


def run_substeps(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    n: int,
    views: tuple[np.ndarray, np.ndarray, np.ndarray],
    schedule: tuple[np.ndarray, np.ndarray],
    limits: tuple[np.ndarray, np.ndarray],
    tau: np.ndarray,
    alpha: float,
) -> None:
    """``n`` physics steps of ``model``/``data`` through the actuator model, compiled.

    Args:
        model, data: the ``mujoco.MjModel`` / ``MjData``.
        n: physics steps.
        views: (q, v, ctrl) — contiguous views of the joints' ``qpos``, ``qvel`` and ``ctrl``.
        schedule: (cmds (k, 5, 12), starts (k,)): the commands (q_des, dq_des, kp, kd, tau_ff)
            active during the steps, each from its start index on (``starts[0] = 0``).
        limits: (hi, lo) torque limits [N m].
        tau: the lag state [N m], advanced in place.
        alpha: the lag's step factor (1: no lag).
    """
    kernel, address = _kernel(), _mj_step_address()
    if kernel is None or address is None:
        raise RuntimeError("the compiled tick is not available here (numba or MuJoCo's library)")
    q, v, ctrl = views
    cmds, starts = schedule
    hi, lo = limits
    kernel(address, model._address, data._address, n, q, v, ctrl, cmds, starts, hi, lo, tau,
            alpha, alpha == 1.0)  # fmt: skip


def warm_up(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    views: tuple[np.ndarray, np.ndarray, np.ndarray],
    limits: tuple[np.ndarray, np.ndarray],
    tau: np.ndarray,
    alpha: float,
) -> None:
    """Compile the kernel (or load it from numba's disk cache) for the types of this world's
    arrays, by a call of no steps — nothing is read or written. A world calls it when it is
    built, so that its first control tick does not stall (a simulated robot board's first
    state would be hundreds of milliseconds late, and the live loop's watchdog stops it)."""
    n_joints = tau.shape[0]
    schedule = (np.zeros((1, 5, n_joints)), np.zeros(1, dtype=np.int64))
    run_substeps(model, data, 0, views, schedule, limits, tau, alpha)
