"""Figures of the experiments: the paper's Fig. 5, success curves, Table I bars (Fig. 6 is
drawn by :func:`quadcatch.catching.demonstrations.plot_fig6`).

Every function takes plain arrays or summaries and writes one PNG (matplotlib's Agg backend, no
display needed); nothing here runs a simulation.

* :func:`plot_prediction` — the paper's Fig. 5: the trajectory predicted from the first 3
  observations against the one from all of them, with the observations, the true path, the
  chosen catch point and the catch plane, in the side, top and front views (the one prediction
  plot: ``quadcatch predict --plot``, the demo and the report).
* :func:`plot_success_curves` — success rate with Wilson 95 % intervals per method against a
  swept value (sensitivity studies, aim offset).
* :func:`plot_table` — success rates and mean power per method, as bars with intervals.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_prediction", "plot_success_curves", "plot_table"]

METHOD_COLOURS = {"plane": "#1f77b4", "min-distance": "#ff7f0e", "gmm": "#2ca02c"}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _colour(method: str, k: int) -> str:
    return METHOD_COLOURS.get(method, f"C{3 + k}")


def _save(fig: Any, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(p, dpi=120)
    _plt().close(fig)
    return p


#: the views of the prediction plot: (horizontal axis, vertical axis, title) as indices in C
PREDICTION_VIEWS = ((0, 2, "side view (x–z)"), (0, 1, "top view (x–y)"), (1, 2, "front view (y–z)"))
_AXIS = ("x [m] (forward)", "y [m] (left)", "z [m] (up)")


def plot_prediction(
    path: str | Path,
    t_obs_s: np.ndarray,
    p_obs_C_m: np.ndarray,
    predict_first: Callable[[np.ndarray], np.ndarray] | None,
    predict_all: Callable[[np.ndarray], np.ndarray] | None,
    *,
    used: Sequence[bool] | np.ndarray | None = None,
    t_truth_s: np.ndarray | None = None,
    p_truth_C_m: np.ndarray | None = None,
    n_first: int = 3,
    x_offset_m: float | None = None,
    catch_point_C_m: Sequence[float] | np.ndarray | None = None,
    catch_label: str = "catch point",
    t_end_s: float | None = None,
    title: str = "",
) -> Path:
    """The paper's Fig. 5 — prediction from the first ``n_first`` vs all observations — in the
    side, top and front views of C (:data:`PREDICTION_VIEWS`), with the chosen catch point and
    the catch plane. The one prediction plot: ``quadcatch predict --plot``, the demo's
    ``prediction.png`` and the report's Fig. 5 all draw it. Written atomically.

    Args:
        path: PNG / PDF / SVG to write.
        t_obs_s: (n,) capture times of the observations [s].
        p_obs_C_m: (n, 3) observed positions in C [m].
        predict_first: t (m,) → (m, 3), the predictor fitted on the first ``n_first`` used
            observations (None: fewer were used).
        predict_all: the same, fitted on all used ones (None: no prediction).
        used: which observations the predictor used (default: all); the others are drawn
            hollow.
        t_truth_s, p_truth_C_m: the object's true path (optional).
        x_offset_m: draw the plane-intersection method's catch plane x = x_offset, labelled.
        catch_point_C_m: the chosen catch point, marked in every view with ``catch_label``.
        t_end_s: draw the predictions until then (default: the truth's end, else 0.15 s after
            the last observation).
    """
    from quadcatch.fileio import atomic_path

    plt = _plt()
    t_obs = np.asarray(t_obs_s, float)
    p_obs = np.asarray(p_obs_C_m, float).reshape(-1, 3)
    mask = np.ones(len(t_obs), bool) if used is None else np.asarray(used, bool)
    t_used = t_obs[mask] if mask.any() else t_obs
    if t_end_s is None:
        t_end_s = float(t_truth_s[-1]) if t_truth_s is not None else float(t_obs[-1]) + 0.15
    tt = np.linspace(float(t_used[0]), max(float(t_end_s), float(t_used[-1])), 200)
    first_idx = np.flatnonzero(mask)[:n_first]
    curves = [
        (predict_first, "--", "#d62728", f"predicted from the first {n_first}"),
        (predict_all, "-", "#1f77b4", f"predicted from all {int(mask.sum())} used"),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for ax, (i, j, name) in zip(axes, PREDICTION_VIEWS, strict=True):
        if p_truth_C_m is not None:
            pt = np.asarray(p_truth_C_m, float)
            ax.plot(pt[:, i], pt[:, j], color="0.6", lw=3, alpha=0.5, label="true path")
        for fn, style, colour, label in curves:
            if fn is not None:
                P = fn(tt)
                ax.plot(P[:, i], P[:, j], style, color=colour, label=label)
        rest = np.setdiff1d(np.flatnonzero(mask), first_idx)
        ax.plot(p_obs[first_idx, i], p_obs[first_idx, j], "o", color="#d62728", ms=7,
                label=f"first {n_first} observations")  # fmt: skip
        ax.plot(p_obs[rest, i], p_obs[rest, j], "o", color="#1f77b4", ms=5,
                label="observations (used)")  # fmt: skip
        if (~mask).any():
            ax.plot(p_obs[~mask, i], p_obs[~mask, j], "o", mfc="none", mec="0.5", ms=5,
                    label="observations (not used)")  # fmt: skip
        if x_offset_m is not None and i == 0:
            ax.axvline(x_offset_m, color="k", lw=0.8, ls=":",
                       label=f"catch plane x = {x_offset_m:.3f} m (plane method)")  # fmt: skip
            ax.annotate(f"catch plane\nx = {x_offset_m:.3f} m", (x_offset_m, 0.02),
                        xycoords=("data", "axes fraction"), fontsize=7, ha="right",
                        xytext=(-3, 0), textcoords="offset points")  # fmt: skip
        if catch_point_C_m is not None:
            c = np.asarray(catch_point_C_m, float)
            ax.plot([c[i]], [c[j]], "*", color="#ff7f0e", mec="k", ms=15, zorder=5,
                    label=catch_label)  # fmt: skip
        ax.set_xlabel(_AXIS[i])
        ax.set_ylabel(_AXIS[j])
        ax.set_title(name)
        ax.grid(alpha=0.3)
        if i == 1:  # the front view, as the robot sees it: left (+y) on the left
            y_mid = 0.5 * (float(np.min(p_obs[:, 1])) + float(np.max(p_obs[:, 1])))
            half = max(0.15, 0.6 * float(np.ptp(p_obs[:, 1])))
            ax.set_xlim(y_mid + half, y_mid - half)
        else:
            ax.invert_xaxis()  # the object flies towards −x, drawn left to right
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title or "prediction in the catch frame C")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_success_curves(
    path: str | Path,
    curves: Mapping[str, Sequence[tuple[float, Mapping[str, Any]]]],
    *,
    x_label: str,
    default_x: float | None = None,
    title: str = "",
) -> Path:
    """Success rate per method against a swept value, with Wilson 95 % intervals.

    Args:
        curves: series name → [(x, campaign summary["methods"])…]; one panel per series.
        x_label: axis label with unit.
        default_x: mark the default configuration's value.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, len(curves), figsize=(5.2 * len(curves), 3.8), squeeze=False)
    for ax, (series, pts) in zip(axes[0], curves.items(), strict=True):
        pts = sorted(pts, key=lambda p: p[0])
        methods = list(pts[0][1]) if pts else []
        n_m = max(len(methods), 1)
        span = (pts[-1][0] - pts[0][0]) if len(pts) > 1 else 1.0
        for k, m in enumerate(methods):
            xs = np.array([p[0] for p in pts]) + (k - (n_m - 1) / 2) * 0.012 * span
            rate = np.array([p[1][m]["success_rate"] for p in pts], float)
            lo = np.array([p[1][m]["ci95"][0] for p in pts], float)
            hi = np.array([p[1][m]["ci95"][1] for p in pts], float)
            ax.errorbar(
                xs,
                100 * rate,
                yerr=100 * np.vstack([rate - lo, hi - rate]),
                marker="o",
                capsize=3,
                color=_colour(m, k),
                label=m,
            )
        if default_x is not None:
            ax.axvline(default_x, color="0.5", ls=":", lw=1, label="default")
        ax.set_ylim(-3, 103)
        ax.set_xlabel(x_label)
        ax.set_ylabel("success [%]")
        ax.grid(alpha=0.3)
        if series:
            ax.set_title(series)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def plot_table(
    path: str | Path, groups: Mapping[str, Mapping[str, Any]], *, title: str = ""
) -> Path:
    """Success rate (with Wilson intervals) and mean power per method, one bar group per
    campaign (e.g. centre, low, right, left, up)."""
    plt = _plt()
    names = list(groups)
    methods = list(next(iter(groups.values()))) if groups else []
    width = 0.8 / max(len(methods), 1)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    x = np.arange(len(names))
    for k, m in enumerate(methods):
        rate = np.array([groups[g][m]["success_rate"] or 0.0 for g in names])
        lo = np.array([groups[g][m]["ci95"][0] for g in names])
        hi = np.array([groups[g][m]["ci95"][1] for g in names])
        pw = np.array(
            [
                np.nan if groups[g][m]["mean_power_w"] is None else groups[g][m]["mean_power_w"]
                for g in names
            ]
        )
        off = x + (k - (len(methods) - 1) / 2) * width
        a1.bar(
            off,
            100 * rate,
            width,
            yerr=100 * np.vstack([rate - lo, hi - rate]),
            capsize=3,
            color=_colour(m, k),
            label=m,
        )
        a2.bar(off, pw, width, color=_colour(m, k), label=m)
    for ax, yl in ((a1, "success [%] (95 % CI)"), (a2, "mean mechanical power [W]")):
        ax.set_xticks(x, names)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3, axis="y")
    a1.set_ylim(0, 118)
    a1.legend(fontsize=8, loc="upper center", ncol=max(len(methods), 1))
    if title:
        fig.suptitle(title)
    return _save(fig, path)
