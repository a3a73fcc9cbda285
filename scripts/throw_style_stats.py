"""The throw styles checked by their statistics: N planned throws per style (the whole plan: the
draws and the drag-aware release-velocity solve), the mean and RMS of |ω| and of the angle
between the pinch line (C's y) and the nearest face normal at release — against a 10⁵-draw Monte
Carlo of the style's draw (which tests/sim/test_throw_style.py checks against an independent
Monte Carlo of the CONTRACT's definition and its closed forms) — and the same at the catch plane
after the simulated free flight (which may turn an intermediate-axis spin into a tumble).

    OMP_NUM_THREADS=1 .venv/bin/python scripts/throw_style_stats.py [--n 1000] [--object B]
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from quadcatch.conventions import OBJECTS, THROW_STYLES, X_OFFSET_M
from quadcatch.seeds import episode_streams
from quadcatch.sim.episode import EpisodeConfig, get_world
from quadcatch.sim.episode_world import get_flight
from quadcatch.sim.thrower import attitude_statistics, draw_release_attitude, plan_throw

N_MC = 100_000
KEYS = ("spin_mean_rev_s", "spin_rms_rev_s", "face_angle_mean_deg", "face_angle_rms_deg")


def _at_arrival(flight, plan) -> tuple[np.ndarray, np.ndarray] | None:
    n = math.ceil(1.5 * plan.flight_time_s / flight.timestep_s) + 2
    ps, qs, ws = flight.simulate_attitude(
        plan.release_pos_C, plan.release_vel_C, plan.release_quat_C, plan.spin_C_rad_s, n
    )
    x = ps[:, 0]
    idx = np.nonzero((x[:-1] > X_OFFSET_M) & (x[1:] <= X_OFFSET_M))[0]
    if idx.size == 0:
        return None
    k = int(idx[0]) + 1  # the first step at or past the catch plane
    return qs[k], ws[k]


def run(style: str, n: int, object_name: str) -> dict[str, object]:
    cfg = EpisodeConfig(object_name=object_name, throw_style=style)
    world = get_world(cfg)
    world.reset(0)
    flight = get_flight(world, cfg)
    rel_q, rel_w, arr_q, arr_w = [], [], [], []
    for seed in range(n):
        plan = plan_throw(cfg.throw_config(), episode_streams(seed)[0], world.workspace,
                          cfg.aim, flight=flight)  # fmt: skip
        rel_q.append(plan.release_quat_C)
        rel_w.append(plan.spin_C_rad_s)
        arr = _at_arrival(flight, plan)
        if arr is not None:
            arr_q.append(arr[0])
            arr_w.append(arr[1])
    rng = np.random.default_rng(12345)
    size = OBJECTS[object_name].size_m
    mc = [draw_release_attitude(THROW_STYLES[style], size, rng) for _ in range(N_MC)]
    return {
        "style": style,
        "throws": n,
        "monte_carlo": attitude_statistics(
            np.array([q for q, _ in mc]), np.array([w for _, w in mc])
        ),
        "release": attitude_statistics(np.array(rel_q), np.array(rel_w)),
        "arrival": attitude_statistics(np.array(arr_q), np.array(arr_w)),
        "arrived": len(arr_q),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="throws per style (default 1000)")
    ap.add_argument("--object", default="B", help="object (default B)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = [run(s, args.n, args.object) for s in THROW_STYLES]
    if args.json:
        print(json.dumps(rows))
        return 0
    print(f"object {args.object}, {args.n} planned throws per style, centre aim; release against "
          f"a {N_MC}-draw Monte Carlo of the style (ratio)\n")  # fmt: skip
    print(
        "| style | where | mean |ω| rev/s | RMS |ω| rev/s | mean face angle ° | RMS face angle ° |"
    )
    print("|---|---|---|---|---|---|")
    worst = 0.0
    for r in rows:
        mc = r["monte_carlo"]
        for where in ("monte_carlo", "release", "arrival"):
            st = r[where]
            cells = []
            for k in KEYS:
                v = st[k]  # type: ignore[index]
                if where == "release":
                    ratio = v / mc[k]  # type: ignore[index]
                    worst = max(worst, abs(ratio - 1.0))
                    cells.append(f"{v:.3f} ({ratio:.3f})")
                else:
                    cells.append(f"{v:.3f}")
            print(f"| {r['style']} | {where.replace('_', ' ')} | " + " | ".join(cells) + " |")
    print(
        f"\nworst |planned / Monte Carlo − 1| at release: {worst:.3f} (within 5 %: {worst <= 0.05})"
    )
    return 0 if worst <= 0.05 else 1


if __name__ == "__main__":
    sys.exit(main())
