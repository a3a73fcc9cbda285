"""Catch demonstrations → the reach mixture of the GMM method (seed paper Sec. III-D1, method 3).

The paper: "we performed 100 catching demonstrations by throwing the object towards the
quadruped, and a human manually directed the quadruped to catch the object with its front feet.
The final positions where the object was caught were recorded", then fitted a GMM by EM with the
number of components chosen by BIC (K = 1).

Here the human is replaced by a **simulated operator** (:class:`DemoOperator`) that knows the
object's true trajectory (the world's own free-flight simulation of the throw) and:

1. waits ``reaction_s`` after the release (a person needs time to see the throw), then commits to
   one catch point on the true path;
2. the candidates are the path points the closed feet can reach
   (:meth:`~quadcatch.robot.workspace.Workspace.reachable`) that the object reaches at least
   ``min_lead_s`` after that decision (the feet need time to get there);
3. it **prefers points near the centre between the feet in their nominal configuration**, as a
   person steering the legs towards a comfortable catch would: a candidate at distance ``d`` from
   the nominal centre is drawn with probability ∝ ``exp(−d² / (2 σ²))``, σ = ``preference_m``
   (5 cm by default — how much the choice varies from throw to throw, at the scale of the object
   sizes and of the ±2 cm target tolerance);
4. it drives the open feet around that point with the very same controller and closes at the
   controller's threshold before the (exactly known) arrival time.

Throws: objects A–C only (D is the test object), aims drawn uniformly over the closed-feet
workspace's extent around the catch plane (``WorkspaceBounds.x/y/z_range_m``, points outside
the reachable set redrawn), the CONTRACT's throw scatter on top. Only successful catches are kept.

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

Chosen on the tuning throws (A–C, the paper's rule; never D): GMM method at t_thresh 0.11 s on
36 throws caught 18 with the pick fit (BIC: K = 1, as the paper), 16 with the final-position fit
(K = 3) and 12 with the catch-position fit (K = 3, two lobes at y ≈ ±5 cm and one against the
belly that pull the catch points off-centre); docs/catching.md has the commands.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.catching.pipeline import FrameOutcome
from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import GMM_COMPONENTS_MAX, TRAINING_OBJECTS
from quadcatch.errors import ConfigError, DataError
from quadcatch.perception.measurement import Measurement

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
class OperatorPolicy:
    """The simulated operator's randomised catch-point policy (see the module docstring).

    Attributes:
        preference_m: σ of the preference for points near the nominal centre [m].
        reaction_s: time from release until the operator commits to a point [s].
        min_lead_s: the chosen point is reached at least this long after the decision [s].
    """

    preference_m: float = 0.05
    reaction_s: float = 0.12
    min_lead_s: float = 0.15

    def __post_init__(self) -> None:
        require_positive("preference_m", self.preference_m)
        require_non_negative("reaction_s", self.reaction_s)
        require_non_negative("min_lead_s", self.min_lead_s)


class DemoOperator:
    """Stands in for the estimator of the pipeline during a demonstration: knows the true path,
    picks one catch point by :class:`OperatorPolicy`, and hands it out as the target.

    Args:
        policy: the randomised policy.
        rng: its random stream (one per demonstration).
    """

    def __init__(self, policy: OperatorPolicy, rng: np.random.Generator) -> None:
        self.policy = policy
        self.rng = rng
        self.pick_C_m: np.ndarray | None = None
        self.pick_t_s: float | None = None
        self._t_decide = math.inf

    def start(self, plan: Any, path: tuple[np.ndarray, np.ndarray], workspace: Any) -> None:
        """Choose the catch point for this throw (called by the episode before the first tick)."""
        ts, ps = path
        t_dec = float(plan.release_t_s) + self.policy.reaction_s
        self._t_decide = t_dec
        ok = (ts >= t_dec + self.policy.min_lead_s) & (ps[:, 0] > 0.0)
        idx = np.nonzero(ok)[0]
        self.pick_C_m = None
        self.pick_t_s = None
        if idx.size == 0:
            return
        reach = workspace.reachable_many(ps[idx], True)
        idx = idx[reach]
        if idx.size == 0:
            return
        d2 = np.sum((ps[idx] - np.asarray(workspace.nominal_center_C)) ** 2, axis=1)
        logw = -0.5 * d2 / self.policy.preference_m**2
        w = np.exp(logw - logw.max())
        k = int(self.rng.choice(idx.size, p=w / w.sum()))
        self.pick_C_m = ps[idx[k]].copy()
        self.pick_t_s = float(ts[idx[k]])

    def process(self, m: Measurement, t_now_s: float) -> FrameOutcome:
        """The operator's target once decided (the measurement itself is not needed)."""
        if self.pick_C_m is None or t_now_s < self._t_decide:
            reason = "never_in_reach" if self.pick_C_m is None else "operator_waiting"
            return FrameOutcome(m, t_now_s, True, False, None, None, None, reason)
        return FrameOutcome(
            m, t_now_s, True, False, None, self.pick_C_m.copy(), self.pick_t_s, None
        )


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


@dataclass(frozen=True)
class CollectReport:
    demos: list[Demo]
    attempts: int
    reasons: dict[str, int]
    settings: dict[str, Any]


def demo_seed(seed: int, i: int) -> tuple[int, np.random.Generator]:
    """(episode seed, operator/aim generator) of attempt ``i`` of a collection with ``seed``."""
    ss = np.random.SeedSequence([int(seed), int(i)])
    a, b = ss.spawn(2)
    return int(a.generate_state(1)[0]), np.random.default_rng(b)


def draw_aim(workspace: Any, rng: np.random.Generator, max_tries: int = 1000) -> np.ndarray:
    """A point uniform over the closed-feet workspace's extent around the catch plane."""
    b = workspace.bounds
    lo = np.array([b.x_range_m[0], b.y_range_m[0], b.z_range_m[0]])
    hi = np.array([b.x_range_m[1], b.y_range_m[1], b.z_range_m[1]])
    for _ in range(max_tries):
        p = lo + (hi - lo) * rng.random(3)
        if workspace.reachable(p, True):
            return p
    raise ConfigError("could not draw an aim inside the closed-feet workspace")


def collect_demos(
    n: int,
    seed: int,
    *,
    policy: OperatorPolicy | None = None,
    objects: Sequence[str] = TRAINING_OBJECTS,
    t_thresh_s: float | None = None,
    max_attempts: int | None = None,
    progress: Callable[[int, int, int], None] | None = None,
) -> CollectReport:
    """Collect ``n`` successful demonstrations (at most ``max_attempts`` throws, default 6 n).

    Raises:
        ConfigError: a non-training object, n < 1.
    """
    from quadcatch.catching.tuning import check_objects
    from quadcatch.sim.episode import EpisodeConfig, get_world, run_episode

    require(n >= 1, f"n must be ≥ 1, got {n}")
    objs = check_objects(objects)
    pol = policy or OperatorPolicy()
    limit = max_attempts if max_attempts is not None else 6 * n
    demos: list[Demo] = []
    reasons: dict[str, int] = {}
    i = 0
    while len(demos) < n and i < limit:
        ep_seed, rng = demo_seed(seed, i)
        obj = objs[int(rng.integers(len(objs)))]
        kw: dict[str, Any] = {"method": "plane", "object_name": obj, "perception": "oracle",
                              "controller": "paper"}  # fmt: skip  # the shipped demos' controller
        if t_thresh_s is not None:
            kw["t_thresh_s"] = t_thresh_s
        base = EpisodeConfig(**kw)
        aim = draw_aim(get_world(base).workspace, rng)
        cfg = dataclasses.replace(base, aim=",".join(repr(float(v)) for v in aim))
        op = DemoOperator(pol, rng)
        r = run_episode(cfg, ep_seed, operator=op)
        if r.success and op.pick_C_m is not None and r.catch_position_C_m is not None:
            demos.append(
                Demo(i, ep_seed, obj, _t3(aim), _t3(op.pick_C_m), _t3(r.catch_position_C_m),
                     _t3(r.final_position_C_m))
            )  # fmt: skip
        else:
            key = r.reason or "not_kept"
            reasons[key] = reasons.get(key, 0) + 1
        i += 1
        if progress is not None:
            progress(len(demos), i, n)
    settings = {
        "n": n,
        "seed": seed,
        "objects": list(objs),
        "policy": dataclasses.asdict(pol),
        "t_thresh_s": t_thresh_s,
        "max_attempts": limit,
    }
    return CollectReport(demos, i, reasons, settings)


def _t3(v: Any) -> tuple[float, float, float]:
    a = [float(x) for x in v]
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
    if not p.is_file():
        raise DataError(
            "demonstrations file does not exist; make one with `quadcatch demos collect`",
            path=str(p),
        )
    pts: list[list[float]] = []
    names: list[str] = []
    with p.open(newline="", encoding="utf-8") as fh:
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
    return np.asarray(pts), names


@dataclass(frozen=True)
class FitReport:
    gmm: Any
    bic: list[dict[str, float]]
    selected_k: int
    n_points: int
    coverage: dict[str, float]


def fit_demos(
    points: np.ndarray, *, k_max: int = GMM_COMPONENTS_MAX, seed: int = 0, workspace: Any = None,
    source_sha256: str | None = None, position: str = "pick",
) -> FitReport:  # fmt: skip
    """Fit the reach mixture by EM + BIC (:meth:`ReachGmm.fit`) and measure the coverage."""
    from quadcatch.catching.reach_gmm import ReachGmm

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


def coverage(points: np.ndarray, workspace: Any, radius_m: float = 0.03) -> dict[str, float]:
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


def plot_fig6(gmm: Any, points: np.ndarray, path: str | Path, workspace: Any = None) -> None:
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
