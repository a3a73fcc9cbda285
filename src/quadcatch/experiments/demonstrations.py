"""Catch demonstrations in the simulator (seed paper Sec. III-D1, method 3): the collection.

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

What is recorded and how the mixture is fitted: :mod:`quadcatch.catching.demonstrations`.
Which recorded position the shipped mixture is fitted on was chosen on the tuning throws (A–C,
never D); the comparison and its commands are in docs/catching.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadcatch.catching.demonstrations import Demo, point3
from quadcatch.catching.estimator import FrameOutcome
from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import TRAINING_OBJECTS
from quadcatch.errors import ConfigError
from quadcatch.perception.measurement import Measurement
from quadcatch.robot.workspace import Workspace
from quadcatch.seeds import demonstration_seed
from quadcatch.sim.thrower import ThrowPlan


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

    def start(
        self, plan: ThrowPlan, path: tuple[np.ndarray, np.ndarray], workspace: Workspace
    ) -> None:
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
class CollectReport:
    demos: list[Demo]
    attempts: int
    reasons: dict[str, int]
    settings: dict[str, Any]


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
    from quadcatch.experiments.tuning import check_objects
    from quadcatch.sim.episode import EpisodeConfig, get_world, run_episode

    require(n >= 1, f"n must be ≥ 1, got {n}")
    objs = check_objects(objects)
    pol = policy or OperatorPolicy()
    limit = max_attempts if max_attempts is not None else 6 * n
    demos: list[Demo] = []
    reasons: dict[str, int] = {}
    i = 0
    while len(demos) < n and i < limit:
        ep_seed, rng = demonstration_seed(seed, i)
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
                Demo(
                    i,
                    ep_seed,
                    obj,
                    point3(aim),
                    point3(op.pick_C_m),
                    point3(r.catch_position_C_m),
                    point3(r.final_position_C_m),
                )
            )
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
