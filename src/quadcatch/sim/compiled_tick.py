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
Python around them cost more than the physics; numba compiles it at first use (cached on disk,
``cache=True``) from a wheel on PyPI — no compiler step for a user — and its absence only costs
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
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from quadcatch.errors import ConfigError

if TYPE_CHECKING:
    import mujoco
    from llvmlite import ir as llvm_ir
    from numba.core.base import BaseContext
    from numba.core.typing.templates import Signature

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
    """The compiled substep loop (numba caches its machine code on disk), or ``None`` without
    numba; built at first use, so that importing the simulator does not import numba."""
    try:
        import numba
        from llvmlite import ir
        from numba import types
        from numba.extending import intrinsic
    except ImportError:
        return None

    @intrinsic
    def call_step(
        typingctx: object, fn: object, model: object, data: object
    ) -> tuple[Signature, Callable[..., llvm_ir.Value]]:
        """``fn(model, data)`` for a C function ``void (*)(const mjModel*, mjData*)`` given as
        addresses (a call through a pointer, so the compiled code holds no address)."""
        sig = types.void(types.intp, types.intp, types.intp)

        def codegen(
            context: BaseContext,
            builder: llvm_ir.IRBuilder,
            signature: Signature,
            args: Sequence[llvm_ir.Value],
        ) -> llvm_ir.Value:
            fnptr, m, d = args
            voidptr = ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [voidptr, voidptr])
            f = builder.inttoptr(fnptr, fnty.as_pointer())
            builder.call(f, [builder.inttoptr(m, voidptr), builder.inttoptr(d, voidptr)])
            # the C function returns nothing; numba's codegen must still hand back an LLVM
            # value, and for a ``void`` signature that is its dummy value (numba's API for it)
            return context.get_dummy_value()

        return sig, codegen

    @numba.njit(cache=True, nogil=True)
    def run_kernel(  # pragma: no cover - compiled; tested through World.step_control
        step_fn: int,
        model_ptr: int,
        data_ptr: int,
        n: int,
        q: np.ndarray,
        v: np.ndarray,
        ctrl: np.ndarray,
        cmds: np.ndarray,
        starts: np.ndarray,
        hi: np.ndarray,
        lo: np.ndarray,
        tau: np.ndarray,
        alpha: float,
        ideal: bool,
    ) -> None:
        k = 0
        for i in range(n):
            while k + 1 < starts.shape[0] and starts[k + 1] <= i:
                k += 1
            for j in range(tau.shape[0]):
                c = (
                    (cmds[k, 0, j] - q[j]) * cmds[k, 2, j]
                    + (cmds[k, 1, j] - v[j]) * cmds[k, 3, j]
                    + cmds[k, 4, j]
                )
                c = hi[j] if c > hi[j] else (lo[j] if c < lo[j] else c)
                if not ideal:
                    c = tau[j] + (c - tau[j]) * alpha
                tau[j] = c
                ctrl[j] = c
            call_step(step_fn, model_ptr, data_ptr)  # type: ignore[call-arg]

    result: Callable[..., None] = run_kernel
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
