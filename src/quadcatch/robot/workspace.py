"""The catch frame C and the front feet's reachable workspace in C.

**C** (docs/conventions.md): fixed in the world, set when an episode starts; origin at the
midpoint of the two front abduction joints in the kneeling pose; z against gravity; x the
horizontal direction the belly faces (the trunk's −z axis projected onto the floor); y to the left.

**Workspace**: the trunk's pose in C is that of the kneeling keyframe (the robot holds it while
catching), so each front foot's reachable set in C follows from the leg kinematics and the joint
ranges alone. A *catch point* p (the object's centre) is reachable

* **open** when the left foot can reach ``p + (0, y_opened, 0)`` and the right foot
  ``p − (0, y_opened, 0)``,
* **closed** likewise with ``y_closed`` (seed paper Sec. III-D: the feet open at ±y_opened and
  close to ±y_closed about the target),

each foot within its joint ranges and in front of the belly (foot centre at least
:data:`BELLY_CLEARANCE_M` below the trunk's underside plane wherever it lies alongside the trunk).
Queries are analytic (closed-form IK); :meth:`Workspace.nearest_reachable` uses a precomputed
grid of reachable points plus a bisection onto the boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Final, Protocol

import numpy as np
from scipy.spatial import cKDTree

from quadcatch.config import require, require_positive
from quadcatch.conventions import X_OFFSET_M, Y_CLOSED_M, Y_OPENED_M
from quadcatch.errors import ModelError
from quadcatch.geometry import quat_to_matrix
from quadcatch.robot import go1_constants as c
from quadcatch.robot.kinematics import L1, L2, LIMIT_TOL_RAD, D, foot_position, inverse_kinematics

# The trunk's underside lies 0.058 m below its origin [M collision cylinders]; a foot sphere
# (0.023 m) plus 5 mm clearance must stay below it alongside the trunk (|x_trunk| ≤ 0.3 m).
BELLY_HALF_HEIGHT_M: Final[float] = 0.058
BELLY_CLEARANCE_M: Final[float] = BELLY_HALF_HEIGHT_M + c.FOOT_RADIUS_M + 0.005
BELLY_X_EXTENT_M: Final[float] = 0.30


@dataclass(frozen=True)
class CatchFrame:
    """The catch frame C and the trunk pose it was built from.

    Attributes:
        T_world_C: pose of C in the world, 4×4.
        T_world_trunk: the trunk pose C was computed from (the kneeling pose), 4×4.
    """

    T_world_C: np.ndarray
    T_world_trunk: np.ndarray

    @classmethod
    def from_trunk_pose(cls, p_world_trunk_m: np.ndarray, quat_wxyz: np.ndarray) -> CatchFrame:
        """C from a kneeling trunk pose (world position [m], orientation (w, x, y, z)).

        Raises:
            ModelError: if the belly faces (nearly) straight down or up, so that "the horizontal
                direction the belly faces" is undefined (e.g. the robot stands on four legs).
        """
        R = quat_to_matrix(quat_wxyz)
        p = np.asarray(p_world_trunk_m, dtype=float)
        belly = -R[:, 2]
        horiz = np.array([belly[0], belly[1], 0.0])
        n = float(np.linalg.norm(horiz))
        if n < 0.2:
            raise ModelError(
                f"the catch frame needs a pitched-up (kneeling) trunk; the belly direction "
                f"{belly.round(3)} is within "
                f"{math.degrees(math.asin(min(n, 1.0))):.1f}° of vertical"
            )
        x = horiz / n
        z = np.array([0.0, 0.0, 1.0])
        y = np.cross(z, x)
        origin = p + R @ np.array([c.HIP_X_M, 0.0, 0.0])  # midpoint of the front abduction joints
        T = np.eye(4)
        T[:3, :3] = np.column_stack([x, y, z])
        T[:3, 3] = origin
        Tt = np.eye(4)
        Tt[:3, :3] = R
        Tt[:3, 3] = p
        return cls(T, Tt)

    @classmethod
    def from_kneel_keyframe(cls) -> CatchFrame:
        """C for the kneeling keyframe of :mod:`go1_constants` (trunk at KNEEL_TRUNK_POS_M)."""
        return cls.from_trunk_pose(np.array(c.KNEEL_TRUNK_POS_M), np.array(c.KNEEL_TRUNK_QUAT))

    @property
    def T_C_world(self) -> np.ndarray:
        T = np.eye(4)
        R = self.T_world_C[:3, :3]
        T[:3, :3] = R.T
        T[:3, 3] = -R.T @ self.T_world_C[:3, 3]
        return T

    @property
    def T_C_trunk(self) -> np.ndarray:
        """The kneeling trunk's pose in C, 4×4."""
        result: np.ndarray = self.T_C_world @ self.T_world_trunk
        return result

    def to_C(self, p_world_m: np.ndarray) -> np.ndarray:
        """World point(s) (…, 3) → C."""
        T = self.T_C_world
        result: np.ndarray = np.asarray(p_world_m) @ T[:3, :3].T + T[:3, 3]
        return result

    def to_world(self, p_C_m: np.ndarray) -> np.ndarray:
        """C point(s) (…, 3) → world."""
        T = self.T_world_C
        result: np.ndarray = np.asarray(p_C_m) @ T[:3, :3].T + T[:3, 3]
        return result


@dataclass(frozen=True)
class WorkspaceBounds:
    """Extents of the closed-feet workspace used by the aim presets (CONTRACT "Aim presets").

    Attributes:
        catch_point_C: the point on the catch plane x = x_offset at the nominal centre's y, z.
        y_range_m: reachable (closed) y interval along the line through catch_point_C ∥ y.
        z_range_m: reachable (closed) z interval along the line through catch_point_C ∥ z.
        x_range_m: reachable (closed) x interval along the line through catch_point_C ∥ x.
        box_min_C: lower corner of the closed-feet reachable set's bounding box (grid) [m].
        box_max_C: upper corner of that bounding box [m].
    """

    catch_point_C: np.ndarray
    y_range_m: tuple[float, float]
    z_range_m: tuple[float, float]
    x_range_m: tuple[float, float]
    box_min_C: np.ndarray
    box_max_C: np.ndarray


def _leg_reachable_vec(leg: str, P: np.ndarray) -> np.ndarray:
    """Vectorised reachability of foot-centre points P (N, 3) in the trunk frame."""
    _f, s = c.leg_signs(leg)
    h = c.hip_position_in_trunk(leg)
    px, py, pz = (P - h).T
    lo = [c.JOINT_RANGE_RAD[k][0] - LIMIT_TOL_RAD for k in c.JOINT_KINDS]
    hi = [c.JOINT_RANGE_RAD[k][1] + LIMIT_TOL_RAD for k in c.JOINT_KINDS]
    ryz2 = py * py + pz * pz
    ok = ryz2 >= D * D
    zl_abs = np.sqrt(np.maximum(ryz2 - D * D, 0.0))
    cos_k = (px * px + zl_abs * zl_abs - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    ok &= np.abs(cos_k) <= 1.0
    q2 = -np.arccos(np.clip(cos_k, -1.0, 1.0))
    ok &= (q2 >= lo[2]) & (q2 <= hi[2])
    a = L1 + L2 * np.cos(q2)
    b = L2 * np.sin(q2)
    branch_ok = np.zeros_like(ok)
    for sign in (-1.0, 1.0):
        zl = sign * zl_abs
        q0 = np.arctan2(pz, py) - np.arctan2(zl, s * D)
        q0 = (q0 + math.pi) % (2 * math.pi) - math.pi
        q1 = np.arctan2(-px, -zl) - np.arctan2(b, a)
        q1 = np.where(q1 < lo[1], q1 + 2 * math.pi, q1)
        q1 = np.where(q1 > hi[1], q1 - 2 * math.pi, q1)
        branch_ok |= (q0 >= lo[0]) & (q0 <= hi[0]) & (q1 >= lo[1]) & (q1 <= hi[1])
    ok &= branch_ok
    beside = np.abs(P[:, 0]) <= BELLY_X_EXTENT_M
    ok &= ~beside | (P[:, 2] <= -BELLY_CLEARANCE_M)
    result: np.ndarray = ok
    return result


@dataclass(frozen=True)
class _Grid:
    axes: tuple[np.ndarray, np.ndarray, np.ndarray]
    open_pts: np.ndarray
    closed_pts: np.ndarray


class Workspace:
    """Where the front feet can catch, in C (see the module docstring for the definitions).

    Args:
        frame: the catch frame (gives the kneeling trunk pose in C).
        y_opened_m: half-distance of the open feet (paper: 0.15 m).
        y_closed_m: half-distance of the closed feet (paper: 0.01 m).
        grid_step_m: resolution of the precomputed grid used by :meth:`nearest_reachable`.
    """

    def __init__(
        self,
        frame: CatchFrame,
        y_opened_m: float = Y_OPENED_M,
        y_closed_m: float = Y_CLOSED_M,
        grid_step_m: float = 0.015,
        x_offset_m: float = X_OFFSET_M,
    ):
        require_positive("Workspace.y_opened_m", y_opened_m)
        require(y_closed_m >= 0, f"Workspace.y_closed_m must be ≥ 0, got {y_closed_m}")
        require(
            y_closed_m < y_opened_m,
            f"Workspace.y_closed_m ({y_closed_m}) must be < y_opened_m ({y_opened_m})",
        )
        require_positive("Workspace.grid_step_m", grid_step_m)
        self.frame = frame
        self.y_opened_m = y_opened_m
        self.y_closed_m = y_closed_m
        self.x_offset_m = x_offset_m
        self.n_candidates = 8
        T = frame.T_C_trunk
        self._R_C_trunk = T[:3, :3].copy()
        self._p_C_trunk = T[:3, 3].copy()
        self._R_trunk_C = self._R_C_trunk.T.copy()
        kq = c.kneel_q()
        feet = {
            leg: self.trunk_to_C(foot_position(leg, kq[3 * i : 3 * i + 3]))
            for i, leg in enumerate(c.LEGS)
        }
        self.kneel_feet_C: dict[str, np.ndarray] = feet
        self.nominal_center_C: np.ndarray = 0.5 * (feet["FR"] + feet["FL"])
        self.shoulder_C: np.ndarray = self.trunk_to_C(np.array([c.HIP_X_M, 0.0, 0.0]))
        key = (*tuple(np.round(T[:3, :].ravel(), 9)), y_opened_m, y_closed_m, grid_step_m)
        self._grid = _build_grid(key)
        self._trees = {False: cKDTree(self._grid.open_pts), True: cKDTree(self._grid.closed_pts)}
        self.bounds = self._compute_bounds()

    # -- frames --------------------------------------------------------------------------------
    def trunk_to_C(self, p_trunk: np.ndarray) -> np.ndarray:
        """Kneeling-trunk-frame point(s) (…, 3) → C."""
        result: np.ndarray = np.asarray(p_trunk) @ self._R_C_trunk.T + self._p_C_trunk
        return result

    def C_to_trunk(self, p_C: np.ndarray) -> np.ndarray:
        """C point(s) (…, 3) → kneeling trunk frame."""
        result: np.ndarray = (np.asarray(p_C) - self._p_C_trunk) @ self._R_C_trunk
        return result

    # -- queries -------------------------------------------------------------------------------
    def foot_reachable(self, leg: str, p_foot_C: np.ndarray) -> bool:
        """Can ``leg``'s foot centre reach ``p_foot_C`` (C) within its joint ranges and in front
        of the belly? (Scalar closed-form IK, a few µs.)"""
        p = self._R_trunk_C @ (np.asarray(p_foot_C, dtype=float) - self._p_C_trunk)
        if abs(p[0]) <= BELLY_X_EXTENT_M and p[2] > -BELLY_CLEARANCE_M:
            return False
        return inverse_kinematics(leg, p)[1]

    def reachable_many(self, p_C: np.ndarray, closed: bool) -> np.ndarray:
        """Vectorised :meth:`reachable` for points (N, 3) → bool (N,)."""
        P = np.atleast_2d(np.asarray(p_C, dtype=float))
        y = self.y_closed_m if closed else self.y_opened_m
        off = np.array([0.0, y, 0.0])
        result: np.ndarray = _leg_reachable_vec(
            "FL", self.C_to_trunk(P + off)
        ) & _leg_reachable_vec("FR", self.C_to_trunk(P - off))
        return result

    def reachable(self, p_C: np.ndarray, closed: bool) -> bool:
        """Is the catch point ``p_C`` reachable with the feet open (False) or closed (True)?"""
        p = np.asarray(p_C, dtype=float).reshape(3)
        y = self.y_closed_m if closed else self.y_opened_m
        off = np.array([0.0, y, 0.0])
        return self.foot_reachable("FL", p + off) and self.foot_reachable("FR", p - off)

    def nearest_reachable(self, p_C: np.ndarray, closed: bool) -> np.ndarray:
        """The reachable catch point nearest ``p_C`` (``p_C`` itself if reachable) [m].

        The ``n_candidates`` nearest points of the precomputed reachable grid, each bisected
        along its segment towards ``p_C`` onto the set's boundary (to 0.1 mm); the closest of
        those boundary points is returned. Exact when the nearest boundary point is seen along
        one of those segments; otherwise within a small fraction of the grid step.
        """
        p = np.asarray(p_C, dtype=float).reshape(3)
        if self.reachable(p, closed):
            return p.copy()
        pts = self._grid.closed_pts if closed else self._grid.open_pts
        k = min(self.n_candidates, len(pts))
        _, idx = self._trees[closed].query(p, k=k)
        best = None
        best_d = math.inf
        for i in np.atleast_1d(idx):
            inside = pts[int(i)].copy()
            if float(np.linalg.norm(inside - p)) >= best_d:
                continue
            outside = p.copy()
            while float(np.linalg.norm(inside - outside)) > 1e-4:
                mid = 0.5 * (inside + outside)
                if self.reachable(mid, closed):
                    inside = mid
                else:
                    outside = mid
            d = float(np.linalg.norm(inside - p))
            if d < best_d:
                best, best_d = inside, d
        assert best is not None  # k ≥ 1 reachable grid points exist (checked at build)
        result: np.ndarray = best
        return result

    def extent_along(self, p_C: np.ndarray, axis: int, closed: bool) -> tuple[float, float]:
        """The reachable interval of coordinate ``axis`` (0 x, 1 y, 2 z) on the line through
        ``p_C`` parallel to that axis (the connected piece containing ``p_C``, or the nearest
        piece if ``p_C`` itself is not reachable) [m]."""
        p = np.asarray(p_C, dtype=float).reshape(3)
        ts = np.arange(-0.8, 0.8 + 1e-12, 0.002)
        P = np.repeat(p[None, :], len(ts), axis=0)
        P[:, axis] += ts
        ok = self.reachable_many(P, closed)
        if not ok.any():
            raise ModelError(f"no reachable point on the line through {p} along axis {axis}")
        i0 = int(np.argmin(np.abs(ts) + np.where(ok, 0.0, 10.0)))
        lo_i = i0
        while lo_i > 0 and ok[lo_i - 1]:
            lo_i -= 1
        hi_i = i0
        while hi_i < len(ts) - 1 and ok[hi_i + 1]:
            hi_i += 1

        def refine(a: float, b: float) -> float:  # a reachable, b not
            for _ in range(12):
                m = 0.5 * (a + b)
                q = p.copy()
                q[axis] += m
                if self.reachable(q, closed):
                    a = m
                else:
                    b = m
            return a

        lo = refine(ts[lo_i], ts[lo_i] - 0.002) if lo_i > 0 else ts[0]
        hi = refine(ts[hi_i], ts[hi_i] + 0.002) if hi_i < len(ts) - 1 else ts[-1]
        return float(p[axis] + lo), float(p[axis] + hi)

    def _compute_bounds(self) -> WorkspaceBounds:
        cp = np.array([self.x_offset_m, self.nominal_center_C[1], self.nominal_center_C[2]])
        pts = self._grid.closed_pts
        return WorkspaceBounds(
            catch_point_C=cp,
            x_range_m=self.extent_along(cp, 0, closed=True),
            y_range_m=self.extent_along(cp, 1, closed=True),
            z_range_m=self.extent_along(cp, 2, closed=True),
            box_min_C=pts.min(axis=0),
            box_max_C=pts.max(axis=0),
        )


@lru_cache(maxsize=8)
def _build_grid(key: tuple[float, ...]) -> _Grid:
    T = np.array(key[:12]).reshape(3, 4)
    y_open, y_closed, step = key[12], key[13], key[14]
    R, t = T[:, :3], T[:, 3]

    def axis(lo: float, hi: float) -> np.ndarray:  # multiples of step: symmetric about 0
        return step * np.arange(math.floor(lo / step), math.ceil(hi / step) + 1)

    # a box around the front feet's reach in C (each leg is at most 0.426 m long)
    axes = (axis(-0.05, 0.55), axis(-0.35, 0.35), axis(-0.55, 0.45))
    G = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    def mask(y: float) -> np.ndarray:
        off = np.array([0.0, y, 0.0])
        left = (G + off - t) @ R
        right = (G - off - t) @ R
        result: np.ndarray = _leg_reachable_vec("FL", left) & _leg_reachable_vec("FR", right)
        return result

    open_pts = G[mask(y_open)]
    closed_pts = G[mask(y_closed)]
    if len(open_pts) == 0 or len(closed_pts) == 0:
        raise ModelError("the front feet's workspace is empty: check the kneeling keyframe")
    return _Grid(axes, open_pts, closed_pts)


# --- the protocols other modules type against --------------------------------------------
class BoundsLike(Protocol):
    """What the aims need from :class:`WorkspaceBounds`."""

    @property
    def catch_point_C(self) -> np.ndarray: ...

    @property
    def y_range_m(self) -> tuple[float, float]: ...

    @property
    def z_range_m(self) -> tuple[float, float]: ...


class WorkspaceLike(Protocol):
    """What the rest of the package needs from :class:`Workspace` (the controller: the nominal
    centre and the nearest reachable point; the thrower's aims: the centre, the shoulder and
    the bounds) — the type a user's own workspace model must match."""

    @property
    def nominal_center_C(self) -> np.ndarray: ...

    @property
    def shoulder_C(self) -> np.ndarray: ...

    @property
    def bounds(self) -> BoundsLike: ...

    def nearest_reachable(self, p_C: np.ndarray, closed: bool) -> np.ndarray: ...
