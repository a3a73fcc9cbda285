"""The compiled physics tick's kernel (module level, so that numba's disk cache finds it again in
the next process: a function defined inside another one, with an intrinsic in its closure, gets
a new cache key every process and was compiled afresh in each one's first tick);
imported only by :func:`quadcatch.sim.compiled_tick._kernel`, where numba is installed. What it
computes, and why in numba: :mod:`quadcatch.sim.compiled_tick`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

if TYPE_CHECKING:
    from llvmlite import ir as llvm_ir
    from numba.core.base import BaseContext
    from numba.core.typing.templates import Signature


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
        # the C function returns nothing; numba's codegen must still hand back an LLVM value,
        # and for a ``void`` signature that is its dummy value (numba's API for it)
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
    """``n`` physics steps: per step the commands active from ``starts``, per joint the
    actuator model into ``tau`` and ``ctrl``, then ``step_fn(model_ptr, data_ptr)``."""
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
