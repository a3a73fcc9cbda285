"""Finding Unitree's legged-SDK binding (``robot_interface``).

Where the binding comes from, in this order:

1. a folder given as ``Go1Config.sdk_path`` or ``$QUADCATCH_UNITREE_SDK`` holding a self-built
   ``robot_interface*.so`` (``cmake -DPYTHON_BUILD=TRUE`` in unitree_legged_sdk, v3.8.x);
2. the ``unitree-legged-sdk`` wheel from PyPI (``pip install 'quadcatch[go1]'``; 3.8.20231105
   has CPython 3.10–3.12 wheels for Linux x86-64 and a CPython 3.11 one for aarch64), which
   installs it as ``unitree_legged_sdk.robot_interface``;
3. a ``robot_interface`` module already on ``sys.path``.

The binding writes to the process's stdout from C++ ("UDP Initialized…", "Error: Power
Protection.", "End Safety."): the commands that load it send file descriptor 1 to stderr while
it runs (:func:`quadcatch.cli._streams.c_stdout_to_stderr`), so that a command's ``--json``
output stays the only thing on stdout.
"""

from __future__ import annotations

import importlib
import os
import sys
from types import ModuleType

from quadcatch.errors import HardwareError

BUILD_HINT = (
    "the Unitree legged SDK's Python binding `robot_interface` is not importable. Install it "
    "with `pip install 'quadcatch[go1]'` (the unitree-legged-sdk wheel: Linux x86-64, CPython "
    "3.10-3.12; aarch64 CPython 3.11), or build it from source: clone "
    "https://github.com/unitreerobotics/unitree_legged_sdk at a Go1 release (v3.8.x), install "
    "Boost and msgpack-c, then mkdir build && cd build && cmake -DPYTHON_BUILD=TRUE .. && make; "
    "then point QUADCATCH_UNITREE_SDK (or Go1Config.sdk_path) at the folder holding "
    "robot_interface*.so. See docs/hardware.md."
)


def import_sdk(sdk_path: str | None = None) -> ModuleType:
    """The ``robot_interface`` module: from ``sdk_path`` / ``$QUADCATCH_UNITREE_SDK`` if given,
    else the PyPI wheel's ``unitree_legged_sdk.robot_interface``, else ``robot_interface``.

    Raises:
        HardwareError: the binding is missing (with how to install or build it), or the given
            folder does not exist.
    """
    path = sdk_path or os.environ.get("QUADCATCH_UNITREE_SDK")
    if path:
        if not os.path.isdir(path):
            raise HardwareError(f"unitree SDK path {path!r} is not a directory; {BUILD_HINT}")
        if path not in sys.path:
            sys.path.insert(0, path)
        names = ["robot_interface"]
    else:
        names = ["unitree_legged_sdk.robot_interface", "robot_interface"]
    errors = []
    for name in names:
        try:
            return importlib.import_module(name)
        except ImportError as exc:
            errors.append(f"{name}: {exc}")
    raise HardwareError(f"{BUILD_HINT} (import errors: {'; '.join(errors)})") from None
