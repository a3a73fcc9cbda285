"""Cost of the actuator model per physics step (4 per 1 kHz tick).

Run: ``.venv/bin/python benchmarks/bench_actuator.py`` — the median over 7 repeats of 20000
calls (thread CPU time) of the actuator's per-physics-step call as the world makes it
(``torque_floats`` where the tree has it, else ``torque``) with the write into a ``ctrl`` array,
with the default lag and with an ideal actuator. ``--compare /tmp/perf-base .`` runs it on each
tree, interleaved (benchmarks/_compare.py).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _compare import bench_main, median_us


def measure() -> dict[str, float]:
    from quadcatch.robot.interface import JointCommand
    from quadcatch.sim.actuator import ActuatorConfig, ActuatorModel

    out = {}
    for key, lag_s in (("lag", 0.003), ("ideal", 0.0)):
        rng = np.random.default_rng(0)
        act = ActuatorModel(ActuatorConfig(lag_tau_s=lag_s), 0.00025)
        act.send(JointCommand(rng.normal(size=12), rng.normal(size=12), np.full(12, 20.0),
                              np.full(12, 0.5), rng.normal(size=12)))  # fmt: skip
        q, v, ctrl = rng.normal(size=12), rng.normal(size=12), np.zeros(12)
        call = getattr(act, "torque_floats", act.torque)

        def one(call: Any = call, q: Any = q, v: Any = v, ctrl: Any = ctrl) -> None:
            ctrl[:] = call(q, v)

        out[key] = median_us(one, 20000)
    return out


ROWS = [
    ("actuator, one physics step, 3 ms lag (+ ctrl write) [µs]", "lag", ".2f"),
    ("actuator, one physics step, ideal (+ ctrl write) [µs]", "ideal", ".2f"),
]


def main() -> None:
    bench_main(__file__, __doc__, measure, ROWS, width=58)


if __name__ == "__main__":
    main()
