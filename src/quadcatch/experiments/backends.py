"""Where the throws of a campaign or a sweep run: this machine's processes, or a Ray cluster.

Both backends are :class:`concurrent.futures.Executor` s, so the campaign runner, the
reproduction, the fault sweep and the strategy search drive them the same way (``submit`` /
``map`` / ``as_completed``), and only the driver — the process that called them — writes results.

- ``local`` (the default): ``workers`` spawned processes (``workers = 1``: no pool, the throws
  run in the calling process).
- ``ray``: each throw is a Ray task (``num_cpus=1``). Without an address a private Ray instance
  with ``workers`` CPUs starts on this machine (what the tests do); with ``ray_address`` (e.g.
  ``auto`` on a cluster node, or ``ray://head:10001``) the throws go to that cluster. Every
  worker needs the same quadcatch and library versions as the driver (each throw's record names
  the versions and the CPU it ran with, :func:`quadcatch.provenance.host_info`); see
  docs/experiments.md "Running on a cluster".

Ray is an optional extra (``pip install "quadcatch[cluster]"``); it is imported only when the
``ray`` backend is asked for.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import sys
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

from quadcatch.config import require
from quadcatch.errors import HardwareError

BACKENDS: tuple[str, ...] = ("local", "ray")


@dataclass(frozen=True)
class BackendConfig:
    """Which backend runs the throws.

    Attributes:
        backend: one of :data:`BACKENDS`.
        workers: local processes, or the CPUs of a private Ray instance (ignored with an address:
            the cluster's own CPUs decide).
        ray_address: an existing Ray cluster (``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``);
            ``None`` starts a private one. Only with ``backend="ray"``.
    """

    backend: str = "local"
    workers: int = 1
    ray_address: str | None = None

    def __post_init__(self) -> None:
        require(
            self.backend in BACKENDS,
            f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}",
        )
        require(
            not isinstance(self.workers, bool) and isinstance(self.workers, int),
            f"workers must be an integer, got {self.workers!r}",
        )
        require(self.workers >= 1, f"workers must be ≥ 1, got {self.workers}")
        if self.ray_address is not None:
            require(self.backend == "ray", "--ray-address needs --backend ray")
            require(self.ray_address.strip() != "", "--ray-address must not be empty")

    @property
    def parallel(self) -> bool:
        """Whether throws run outside the calling process."""
        return self.backend == "ray" or self.workers > 1

    def describe(self) -> str:
        """One line for reports: ``2 local worker(s)``, ``ray (auto)``, ``ray (2 CPUs here)``."""
        if self.backend == "local":
            return f"{self.workers} local worker(s)"
        if self.ray_address:
            return f"ray ({self.ray_address})"
        return f"ray ({self.workers} CPUs here)"


def open_executor(
    cfg: BackendConfig,
    *,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
    env: Mapping[str, str] | None = None,
    start_method: str = "spawn",
) -> Executor | None:
    """An executor for ``cfg`` (``None`` for one local worker: run in this process).

    Args:
        cfg: the backend.
        initializer: run once in each worker process before its first task (a local pool's
            ``initializer``; on Ray, before the first task each Ray worker process runs).
        initargs: its arguments.
        env: environment variables of every worker (thread limits).
        start_method: how local workers start (``spawn`` or ``fork``).

    Raises:
        HardwareError: ``ray`` asked for but not installed, or the cluster unreachable.
    """
    env = dict(env or {})
    if cfg.backend == "ray":
        return RayExecutor(
            address=cfg.ray_address,
            num_cpus=None if cfg.ray_address else cfg.workers,
            initializer=initializer,
            initargs=initargs,
            env=env,
        )
    if cfg.workers == 1:
        return None
    with worker_environment(env):
        return ProcessPoolExecutor(
            max_workers=cfg.workers,
            mp_context=mp.get_context(start_method),
            initializer=initializer,
            initargs=initargs,
        )


@contextlib.contextmanager
def worker_environment(env: Mapping[str, str]) -> Iterator[None]:
    """``env`` set in ``os.environ`` while local workers start (spawned children inherit the
    environment at start), then restored."""
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise HardwareError(
            'the ray backend needs Ray: pip install "quadcatch[cluster]" (or pip install ray)'
        ) from None
    return ray


#: initialisers already run in this (Ray worker) process, by identity of (function, args)
_INITIALISED: set[tuple[str, str, tuple[Any, ...]]] = set()


def _ray_call(
    init: tuple[Callable[..., None], tuple[Any, ...]] | None,
    fn: Callable[..., Any],
    args: tuple[Any, ...],
    kwargs: dict[str, Any],
) -> Any:
    """The body of every Ray task: the worker's initialiser once, then ``fn``."""
    if init is not None:
        key = (init[0].__module__, init[0].__qualname__, init[1])
        if key not in _INITIALISED:
            init[0](*init[1])
            _INITIALISED.add(key)
    return fn(*args, **kwargs)


class RayExecutor(Executor):
    """A :class:`concurrent.futures.Executor` whose tasks are Ray tasks of one CPU each.

    ``submit`` returns the concurrent future of the task's object reference, so
    ``as_completed`` / ``map`` / ``wait`` work as with a process pool. Starting it connects to
    (or starts) Ray; ``shutdown`` cancels what has not run and disconnects, unless Ray was
    already initialised by the caller, whose session is left as it was.
    """

    def __init__(
        self,
        address: str | None = None,
        num_cpus: int | None = None,
        *,
        initializer: Callable[..., None] | None = None,
        initargs: tuple[Any, ...] = (),
        env: Mapping[str, str] | None = None,
    ) -> None:
        ray = self._ray = _import_ray()
        self._owns = not ray.is_initialized()
        if self._owns:
            kwargs: dict[str, Any] = {
                "include_dashboard": False,
                "log_to_driver": False,
                "configure_logging": False,
                "runtime_env": {"env_vars": {"MUJOCO_GL": "egl", **dict(env or {})}},
            }
            if address is not None:
                kwargs["address"] = address
            else:
                kwargs["num_cpus"] = num_cpus
            try:
                ray.init(**kwargs)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                where = f"the Ray cluster at {address}" if address else "a local Ray instance"
                raise HardwareError(f"could not start or reach {where}: {exc}") from None
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_ray_call)
        self._init = None if initializer is None else (initializer, tuple(initargs))
        self._refs: list[Any] = []
        self._closed = False

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        if self._closed:
            raise RuntimeError("cannot submit to a RayExecutor after shutdown")
        ref = self._remote.remote(self._init, fn, args, kwargs)
        self._refs.append(ref)
        return ref.future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self._closed:
            return
        self._closed = True
        ray = self._ray
        if cancel_futures or not wait:
            for ref in self._refs:
                with contextlib.suppress(Exception):  # a finished task cannot be cancelled
                    ray.cancel(ref, force=True)
        elif self._refs:
            ray.wait(self._refs, num_returns=len(self._refs))
        self._refs.clear()
        if self._owns and ray.is_initialized():
            ray.shutdown()


def task_failure_types() -> tuple[type[BaseException], ...]:
    """The exceptions a backend raises when a worker (not the episode) died: a local pool's
    ``BrokenProcessPool``, Ray's ``RayError`` when Ray is loaded."""
    from concurrent.futures.process import BrokenProcessPool

    types: list[type[BaseException]] = [BrokenProcessPool]
    ray = sys.modules.get("ray")
    if ray is not None:
        exc = getattr(getattr(ray, "exceptions", None), "RayError", None)
        if isinstance(exc, type):
            types.append(exc)
    return tuple(types)


__all__ = [
    "BACKENDS",
    "BackendConfig",
    "RayExecutor",
    "open_executor",
    "task_failure_types",
    "worker_environment",
]
