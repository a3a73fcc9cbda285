"""Catch demonstrations → the reach mixture of the GMM method (seed paper Sec. III-D1, method 3):
the demonstrations' CSV, the fit by EM with K chosen by BIC, coverage and the paper's Fig. 6.

The paper: "we performed 100 catching demonstrations by throwing the object towards the
quadruped, and a human manually directed the quadruped to catch the object with its front feet.
The final positions where the object was caught were recorded", then fitted a GMM by EM with the
number of components chosen by BIC (K = 1). The demonstrations themselves are collected in the
simulator by a simulated operator (:mod:`quadcatch.experiments.demonstrations`) or on a robot.

Which position is "the position where the object was caught"? Three are recorded per catch:

* ``pick_x, pick_y, pick_z`` — the **operator's catch point**: where on the true trajectory it
  directed the feet (and closed) for a throw that was then caught. It lies on the free-flight
  path, which is what the GMM method scores (points of the *predicted trajectory*), and it is
  the analogue of the human's choice in the paper. **Default for the fit.**
* ``x, y, z`` — the **catch position**: the object's centre at the first tick it is held
  between the feet after they closed (where the feet stopped it; 1–10 cm from the pick).
* ``final_x, final_y, final_z`` — the **final position** at the end of the run: on the real
  robot the feet hold the box where they caught it, so the paper's "final positions where the
  object was caught" are all three at once; in simulation a caught box often slides down the
  feet or comes to rest against the chest (x ≈ 0.14 m).

Which one the shipped mixture is fitted on, and why: docs/catching.md.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.conventions import GMM_COMPONENTS_MAX
from quadcatch.errors import ConfigError, DataError
from quadcatch.fileio import input_problem
from quadcatch.robot.workspace import Workspace

CSV_COLUMNS: tuple[str, ...] = (
    "index",
    "seed",
    "object",
    "aim_x",
    "aim_y",
    "aim_z",
    "pick_x",
    "pick_y",
    "pick_z",
    "x",
    "y",
    "z",
    "final_x",
    "final_y",
    "final_z",
)
POSITIONS: tuple[str, ...] = ("catch", "final", "pick")


@dataclass(frozen=True)
class Demo:
    """One kept (successful) demonstration."""

    index: int
    seed: int
    object: str
    aim_C_m: tuple[float, float, float]
    pick_C_m: tuple[float, float, float]
    catch_C_m: tuple[float, float, float]
    final_C_m: tuple[float, float, float]


def point3(v: npt.ArrayLike) -> tuple[float, float, float]:
    a = [float(x) for x in np.asarray(v, dtype=float).ravel()]
    return (a[0], a[1], a[2])


def write_csv(demos: Sequence[Demo], path: str | Path) -> Path:
    """Write the demonstrations (one row each, positions in C [m])."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for d in demos:
            nums = [*d.aim_C_m, *d.pick_C_m, *d.catch_C_m, *d.final_C_m]
            w.writerow([d.index, d.seed, d.object, *(repr(float(v)) for v in nums)])
    return p


def read_csv(path: str | Path, position: str = "catch") -> tuple[np.ndarray, list[str]]:
    """The catch (or final) positions (N, 3) and object names of a demonstrations CSV.

    Raises:
        DataError: a missing file, a wrong header, or a malformed row (named by its line).
    """
    if position not in POSITIONS:
        raise ConfigError(f"position must be one of {', '.join(POSITIONS)}, got {position!r}")
    col = {"pick": 6, "catch": 9, "final": 12}[position]
    p = Path(path)
    problem = input_problem(p)
    if problem is not None:
        raise DataError(
            f"demonstrations file {problem}; make one with `quadcatch demos collect`",
            path=str(p),
        )
    try:
        return _read_csv(p, position, col)
    except UnicodeDecodeError:
        raise DataError(
            "not a text file (a demonstrations file is a CSV written by `quadcatch demos collect`)",
            path=str(p),
        ) from None


def _read_csv(p: Path, position: str, col: int) -> tuple[np.ndarray, list[str]]:
    pts: list[list[float]] = []
    names: list[str] = []
    with p.open(newline="", encoding="utf-8-sig") as fh:  # a byte-order mark is not data
        rows = csv.reader(fh)
        header = next(rows, None)
        if header is None or tuple(h.strip() for h in header) != CSV_COLUMNS:
            raise DataError(f"header must be {','.join(CSV_COLUMNS)}", path=str(p), line=1)
        for lineno, row in enumerate(rows, start=2):
            if not row:
                continue
            if len(row) != len(CSV_COLUMNS):
                raise DataError(f"expected {len(CSV_COLUMNS)} columns, got {len(row)}",
                                path=str(p), line=lineno)  # fmt: skip
            try:
                xyz = [float(row[col]), float(row[col + 1]), float(row[col + 2])]
            except ValueError:
                raise DataError(f"{position} x, y, z must be numbers", path=str(p),
                                line=lineno) from None  # fmt: skip
            if not all(math.isfinite(v) for v in xyz):
                raise DataError(f"{position} x, y, z must be finite", path=str(p), line=lineno)
            pts.append(xyz)
            names.append(row[2])
    if not pts:
        raise DataError("no demonstrations in the file", path=str(p))
    arr = np.asarray(pts)
    far = np.linalg.norm(arr, axis=1)
    if float(far.max()) > MAX_DEMO_DISTANCE_M:
        at = int(np.argmax(far)) + 2
        raise DataError(
            f"{position} position {arr[at - 2].tolist()} lies {far.max():.3g} m from the catch "
            f"frame's origin (the feet reach ≈ 0.2 m): positions must be metres in C — "
            "millimetres?",
            path=str(p),
            line=at,
        )
    return arr, names


#: demonstrations are positions of the front feet in C [m]: none is further than this
MAX_DEMO_DISTANCE_M = 1.0


@dataclass(frozen=True)
class FitReport:
    gmm: Any
    bic: list[dict[str, float]]
    selected_k: int
    n_points: int
    coverage: dict[str, float]


def fit_demos(
    points: np.ndarray, *, k_max: int = GMM_COMPONENTS_MAX, seed: int = 0,
    workspace: Workspace | None = None, source_sha256: str | None = None, position: str = "pick",
) -> FitReport:  # fmt: skip
    """Fit the reach mixture by EM + BIC (:meth:`ReachGmm.fit`) and measure the coverage."""
    gmm = ReachGmm.fit(points, k_max=k_max, seed=seed)
    meta = dict(gmm.meta)
    meta.update({"n_points": len(points), "seed": int(seed), "k_max": int(k_max),
                 "source": "quadcatch demos fit"})  # fmt: skip
    if source_sha256 is not None:
        meta["demos_sha256"] = source_sha256
    meta["demo_position"] = position
    gmm = dataclasses.replace(gmm, meta=meta)
    cov = coverage(points, workspace) if workspace is not None else {}
    return FitReport(gmm, list(gmm.bic), int(gmm.n_components), len(points), cov)


def coverage(points: np.ndarray, workspace: Workspace, radius_m: float = 0.03) -> dict[str, float]:
    """How much of the closed-feet workspace the demonstrations cover.

    ``fraction_within_radius``: of the reachable (closed) grid points with x inside the catch
    extent (``bounds.x_range_m``), the fraction within ``radius_m`` of some demonstration;
    ``*_extent_fraction``: per axis, the demonstrations' span over the workspace's span.
    """
    from scipy.spatial import cKDTree

    b = workspace.bounds
    step = 0.02
    xs = np.arange(b.x_range_m[0], b.x_range_m[1] + 1e-9, step)
    ys = np.arange(b.box_min_C[1], b.box_max_C[1] + 1e-9, step)
    zs = np.arange(b.box_min_C[2], b.box_max_C[2] + 1e-9, step)
    G = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
    G = G[workspace.reachable_many(G, True)]
    d, _ = cKDTree(points).query(G)
    out = {"fraction_within_radius": float(np.mean(d <= radius_m)), "radius_m": radius_m,
           "n_workspace_points": float(len(G))}  # fmt: skip
    for i, ax in enumerate("xyz"):
        span_ws = float(G[:, i].max() - G[:, i].min())
        span_d = float(points[:, i].max() - points[:, i].min())
        out[f"{ax}_extent_fraction"] = span_d / span_ws if span_ws > 0 else 0.0
    return out


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def plot_fig6(
    gmm: ReachGmm, points: np.ndarray, path: str | Path, workspace: Workspace | None = None
) -> None:
    """Side (x–z) and front (y–z) views of the mixture's marginal density with the
    demonstrations, like the seed paper's Fig. 6 (workspace outline at the centre's slice)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w = np.asarray(gmm.weights)
    mu = np.asarray(gmm.means)
    cov = np.asarray(gmm.covariances)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    views = (("side view", 0, 2, "x [m]"), ("front view", 1, 2, "y [m]"))
    pad = 0.08
    for ax, (title, i, j, xlabel) in zip(axes, views, strict=True):
        a = np.linspace(points[:, i].min() - pad, points[:, i].max() + pad, 160)
        c = np.linspace(points[:, j].min() - pad, points[:, j].max() + pad, 160)
        A, Cc = np.meshgrid(a, c)
        P = np.stack([A.ravel(), Cc.ravel()], axis=1)
        dens = np.zeros(len(P))
        for k in range(len(w)):  # the exact 2-D marginal of each component
            m2 = mu[k, [i, j]]
            S = cov[k][np.ix_([i, j], [i, j])]
            Si = np.linalg.inv(S)
            r = P - m2
            q = np.einsum("ni,ij,nj->n", r, Si, r)
            dens += w[k] * np.exp(-0.5 * q) / (2 * math.pi * math.sqrt(np.linalg.det(S)))
        cs = ax.contourf(A, Cc, dens.reshape(A.shape), levels=12, cmap="viridis")
        fig.colorbar(cs, ax=ax, label="density [1/m²]")
        ax.scatter(points[:, i], points[:, j], s=10, c="w", edgecolors="k", linewidths=0.4,
                   label="demonstrations")  # fmt: skip
        if workspace is not None:
            k_other = 1 if i == 0 else 0
            fixed = float(np.asarray(workspace.nominal_center_C)[k_other])
            Q = np.zeros((A.size, 3))
            Q[:, i], Q[:, j], Q[:, k_other] = A.ravel(), Cc.ravel(), fixed
            inside = workspace.reachable_many(Q, True).reshape(A.shape)
            ax.contour(A, Cc, inside.astype(float), levels=[0.5], colors="r", linewidths=1.0)
        ax.set_title(f"{title} (red: closed-feet workspace slice)")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("z [m]")
        ax.set_aspect("equal")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle(f"reach GMM over {len(points)} demonstrations (K = {len(w)}), frame C")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
