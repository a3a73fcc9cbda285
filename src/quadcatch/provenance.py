"""Where a result was computed: the CPU, the host and the library versions.

A campaign's manifest records the driver's versions once; on a cluster the throws run on other
machines, so each throw's record also names the machine and the versions it ran with
(:func:`host_info`, computed once per process). Versions are read from the installed
distributions' metadata (no import of the packages themselves), so asking costs microseconds.
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import platform
from typing import Any

#: the distributions whose versions can change a simulated episode's numbers
RESULT_PACKAGES: tuple[str, ...] = (
    "quadcatch",
    "numpy",
    "scipy",
    "mujoco",
    "scikit-learn",
    "casadi",
    "onnxruntime",
    "opencv-python-headless",
)


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def library_versions(packages: tuple[str, ...] = RESULT_PACKAGES) -> dict[str, str]:
    """``{distribution: version}`` for those of ``packages`` that are installed, plus Python."""
    out = {"python": platform.python_version()}
    for name in packages:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue
    return out


def installed_versions() -> dict[str, str]:
    """Every installed distribution and its version, sorted by name (what ``pip freeze`` shows;
    compare it with ``constraints/lock.txt`` to see whether an install is the pinned one).
    Read once per process (≈ 0.4 s for 170 distributions)."""
    return dict(_installed())


@functools.cache
def _installed() -> tuple[tuple[str, str], ...]:
    out: dict[str, str] = {}
    for dist in importlib.metadata.distributions():
        name = dist.metadata["Name"]
        if name:
            out[str(name).lower().replace("_", "-")] = dist.version
    return tuple(sorted(out.items()))


@functools.cache
def host_info() -> dict[str, Any]:
    """The machine and software this process runs on (cached: it does not change)."""
    return {
        "node": platform.node(),
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "platform": platform.platform(terse=True),
        "versions": library_versions(),
    }
