"""The seed paper's figures from the simulator: Fig. 5 (one throw's prediction from its first
observations and from all of them, against the true path: :func:`figure5`,
:func:`plot_episode_prediction`) and Fig. 6 (the demonstrations and the reach GMM:
:func:`figure6`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from quadcatch.experiments import figures

#: the shipped demonstrations, beside the shipped reach GMM
DEMOS_CSV_NAME = "demos.csv"

__all__ = ["figure5", "figure6", "plot_episode_prediction"]


def figure5(
    fig_dir: Path, *, seed: int = 0, perception: str = "oracle", n_first: int = 3
) -> tuple[str, Path, str]:
    """The paper's Fig. 5 from one simulated centre throw of object D (throw 0 of the study
    seed): the measurements the predictor used, its prediction after the first ``n_first`` and
    after all of them (the paper's predictor, Sec. III-C), and the object's true path."""
    import tempfile

    import numpy as np

    from quadcatch.catching.episode_log import read_log
    from quadcatch.experiments.campaign import throw_seed
    from quadcatch.sim.episode import EpisodeConfig, TickObserver, run_episode

    class _Truth(TickObserver):
        def __init__(self) -> None:
            self.t: list[float] = []
            self.p: list[np.ndarray] = []

        def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
            self._thrower = thrower

        def on_tick(self, world: Any, pipeline: Any) -> None:
            if self._thrower.released:
                self.t.append(float(world.t_s))
                self.p.append(np.array(self._thrower.object_C(world.data), dtype=float))

    s = throw_seed(seed, 0)
    truth = _Truth()
    with tempfile.TemporaryDirectory() as tmp:
        log_path = Path(tmp) / "episode.jsonl"
        res = run_episode(
            EpisodeConfig(method="gmm", aim="center", object_name="D", perception=perception),
            s,
            log_path=str(log_path),
            log_ticks=False,
            observer=truth,
        )
        path = plot_episode_prediction(
            log_path,
            truth.t,
            truth.p,
            fig_dir / "fig5_prediction.png",
            n_first=n_first,
            title=f"Fig. 5: prediction from the first {n_first} vs all observations",
            t_end_s=res.t_arrival_s,
        )
        n_used = sum(1 for f in read_log(log_path).frames if f["used"])
    caption = (
        f"One centre throw of object D (seed {s}, perception {perception}, GMM method): "
        f"{'caught' if res.success else 'missed: ' + str(res.reason)}. The prediction "
        f"from the first {n_first} observations against the one from all {n_used} "
        "the predictor used, and the true path (grey)."
    )
    return ("Fig. 5: trajectory prediction", path, caption)


def plot_episode_prediction(
    log_path: str | Path,
    t_true_s: Sequence[float],
    p_true_C_m: Sequence[Any],
    path: str | Path,
    *,
    n_first: int = 3,
    title: str = "",
    t_end_s: float | None = None,
) -> Path:
    """Fig. 5 for one logged episode: the paper's predictor (Sec. III-C) refitted on the first
    ``n_first`` and on all the observations the episode's predictor used, against the true path
    (``t_true_s``, ``p_true_C_m``, recorded after release).

    Raises:
        ModelError: fewer than ``n_first + 1`` observations were used.
    """
    import numpy as np

    from quadcatch.catching.episode_log import read_log
    from quadcatch.conventions import X_OFFSET_M
    from quadcatch.errors import ModelError
    from quadcatch.estimation.ballistic import make_predictor

    log = read_log(log_path)
    used = [f["measurement"] for f in log.frames if f["used"]]
    if len(used) < n_first + 1:
        raise ModelError(
            f"the prediction plot needs ≥ {n_first + 1} used observations; the episode in "
            f"{log_path} used {len(used)}"
        )
    t_obs = np.array([m["t_capture_s"] for m in used], float)
    p_obs = np.array([m["p_C_m"] for m in used], float)

    def fitted(n: int) -> Callable[[np.ndarray], np.ndarray]:
        pred = make_predictor("paper")
        for t, p in zip(t_obs[:n], p_obs[:n], strict=True):
            pred.update(float(t), p)
        return lambda ts: np.array([pred.position(float(t)) for t in ts])

    t_true, p_true = np.asarray(t_true_s, float), np.asarray(p_true_C_m, float)
    t_end = float(t_end_s if t_end_s is not None else t_obs[-1]) + 0.05
    keep = t_true <= t_end
    catch, label = _chosen_catch_point(log)
    return figures.plot_prediction(
        path,
        t_obs,
        p_obs,
        fitted(n_first),
        fitted(len(t_obs)),
        t_truth_s=t_true[keep] if keep.any() else None,
        p_truth_C_m=p_true[keep] if keep.any() else None,
        n_first=n_first,
        x_offset_m=X_OFFSET_M,
        catch_point_C_m=catch,
        catch_label=label,
        t_end_s=t_end,
        title=title,
    )


def _chosen_catch_point(log: Any) -> tuple[Any, str]:
    """The episode's catch point: the target the feet closed on (the result's), else the last
    target the selector chose; with its legend label."""
    method = (log.header.get("pipeline") or {}).get("method") or "the method"
    res = log.result or {}
    if res.get("target_at_close_C_m") is not None:
        return res["target_at_close_C_m"], f"catch point the feet closed on ({method})"
    for f in reversed(log.frames):
        pos = (f.get("target") or {}).get("position_m")
        if pos is not None:
            return pos, f"last catch point ({method})"
    return None, ""


def figure6(fig_dir: Path) -> tuple[str, Path, str]:
    """The paper's Fig. 6 from the shipped demonstrations and reach GMM (the demonstrations
    module's own plot, :func:`quadcatch.catching.demonstrations.plot_fig6`)."""
    from quadcatch.catching.demonstrations import plot_fig6, read_csv
    from quadcatch.catching.reach_gmm import DEFAULT_GMM_PATH, load_gmm
    from quadcatch.robot.workspace import CatchFrame, Workspace

    gmm = load_gmm(None)
    demos = DEFAULT_GMM_PATH.with_name(DEMOS_CSV_NAME)
    pts, _ = read_csv(demos)  # DataError naming `quadcatch demos collect` when missing
    path = fig_dir / "fig6_reach_gmm.png"
    plot_fig6(gmm, pts, path, workspace=Workspace(CatchFrame.from_kneel_keyframe()))
    caption = (
        f"{len(pts)} successful demonstration catch positions ({demos.name}, objects A–C) "
        f"and the density of the shipped mixture (K = {gmm.n_components}), side and front views."
    )
    return ("Fig. 6: demonstrations and the reach GMM", path, caption)
