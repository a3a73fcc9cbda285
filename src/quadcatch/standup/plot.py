"""A figure of the planned stand-up: trunk pitch and joint angles, feed-forward torques and
ground forces over time, with the contact phases shaded (issue "stand-up", Sec. 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from quadcatch.standup.optimize import (
    PHASE_ALL_FEET,
    PHASE_KNEEL,
    PHASE_REAR_FEET,
    PlanarTrajectory,
)

_PHASE_NAMES = {PHASE_ALL_FEET: "four feet", PHASE_REAR_FEET: "rear feet", PHASE_KNEEL: "kneel"}
_PHASE_COLOURS = {PHASE_ALL_FEET: "#e8f0fa", PHASE_REAR_FEET: "#fbf0e0", PHASE_KNEEL: "#e8f6e8"}


def plot_plan(traj: PlanarTrajectory, path: str | Path) -> Path:
    """Write the figure (PNG, PDF or SVG by suffix) and return its path.

    Panels: (1) trunk pitch (nose-up, deg) and the lumped joint angles (deg); (2) per-motor
    feed-forward torques τ_d (half the lumped torque) against the Go1 limits; (3) ground
    normal and tangential forces of the lumped front feet, rear feet and rear knees.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quadcatch.robot import go1_constants as g1

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    t = traj.t_s
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for ax in axes:
        start = 0
        for k in range(1, len(t) + 1):
            if k == len(t) or traj.phase[k] != traj.phase[start]:
                ph = int(traj.phase[start])
                ax.axvspan(t[start], t[min(k, len(t) - 1)], color=_PHASE_COLOURS[ph], lw=0)
                if ax is axes[0]:
                    ax.text(
                        (t[start] + t[min(k, len(t) - 1)]) / 2,
                        1.0,
                        _PHASE_NAMES[ph],
                        transform=ax.get_xaxis_transform(),
                        ha="center",
                        va="bottom",
                    )
                start = k
    ax = axes[0]
    ax.plot(t, -np.degrees(traj.q[:, 2]), "k", lw=2, label="trunk pitch (nose up)")
    for i, name in zip(
        range(3, 7), ("front thigh", "front knee", "rear thigh", "rear knee"), strict=True
    ):
        ax.plot(t, np.degrees(traj.q[:, i]), label=name)
    ax.set_ylabel("angle [deg]")
    ax.legend(fontsize=8, ncol=3, loc="lower left")
    ax = axes[1]
    limits = (g1.TORQUE_LIMIT_NM["thigh"], g1.TORQUE_LIMIT_NM["calf"])
    for j, name in enumerate(("front thigh", "front knee", "rear thigh", "rear knee")):
        ax.plot(t, 0.5 * traj.tau_nm[:, j], label=name)
    for lim in limits:
        ax.axhline(lim, color="grey", ls=":", lw=1)
        ax.axhline(-lim, color="grey", ls=":", lw=1)
    ax.set_ylabel("τ_d per motor [N m]")
    ax.legend(fontsize=8, ncol=4, loc="lower left")
    ax = axes[2]
    for arr, name in (
        (traj.f_front_n, "front feet"),
        (traj.f_rear_n, "rear feet"),
        (traj.f_knee_n, "rear knees"),
    ):
        line = ax.plot(t, arr[:, 1], label=f"{name} normal")[0]
        ax.plot(t, arr[:, 0], ls="--", color=line.get_color(), label=f"{name} tangential")
    ax.set_ylabel("ground force, pair [N]")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8, ncol=3, loc="upper left")
    rep = traj.report
    fig.suptitle(
        f"Planned stand-up — IPOPT {rep.status}, {rep.iterations} it, "
        f"{rep.solve_time_s:.1f} s, max violation {rep.max_constraint_violation:.1e}",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
