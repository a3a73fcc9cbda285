"""Replaying an episode log through estimation and selection: the logged measurements, fed at
the ticks they were used to the estimator the pipeline builds (:func:`~quadcatch.catching.
estimator.build_estimator`), give the logged targets bit for bit; another method or predictor
shows what it would have chosen (``quadcatch replay``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from quadcatch.catching.episode_log import LoadedLog
from quadcatch.catching.estimator import CatchEstimator, FrameOutcome, build_estimator
from quadcatch.catching.pipeline import PipelineConfig
from quadcatch.catching.reach_gmm import ReachGmm, load_gmm
from quadcatch.catching.settings import CatchSettings
from quadcatch.config import from_mapping, to_dict
from quadcatch.errors import ConfigError, DataError
from quadcatch.perception.measurement import measurement_from_dict


@dataclass(frozen=True)
class ReplayReport:
    """How the targets of a replay differ from the logged ones.

    Attributes:
        n_frames: frame records replayed.
        n_targets_logged / n_targets_replayed: frames with a target in each.
        max_position_diff_m / max_time_diff_s: largest differences where both had a target.
        n_presence_diff: frames where exactly one of them had a target.
        exact: every target identical (position, time, presence) bit for bit.
        final_logged / final_replayed: the targets at the last frame processed before the feet
            closed (the one the controller froze), as ``{"position_m", "t_s"}`` or ``None``.
        per_frame: per frame ``[t_processed_s, |Δp| or None, Δt or None]``.
    """

    n_frames: int
    n_targets_logged: int
    n_targets_replayed: int
    max_position_diff_m: float
    max_time_diff_s: float
    n_presence_diff: int
    exact: bool
    final_logged: dict[str, Any] | None
    final_replayed: dict[str, Any] | None
    settings: dict[str, Any]
    per_frame: list[list[float | None]]

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _logged_pipeline(header: dict[str, Any]) -> dict[str, Any]:
    """The logged pipeline settings: from the catching settings the header stores whole, or a
    log written before it did, its ``pipeline`` table."""
    if isinstance(header.get("catch"), dict):
        return to_dict(CatchSettings.from_mapping(header["catch"]).pipeline)
    return dict(header["pipeline"])


def _replay_estimator(
    log: LoadedLog, method: str | None, predictor: str | None, gmm_path: str | None
) -> tuple[CatchEstimator, dict[str, str]]:
    """The estimator a replay re-runs — the logged pipeline settings, or ``method`` /
    ``predictor`` / ``gmm_path`` instead — built by the pipeline's own
    :func:`~quadcatch.catching.estimator.build_estimator`, and the names it used beside the
    logged ones."""
    h = log.header
    try:
        logged = _logged_pipeline(h)
        center = [float(v) for v in h["center_C_m"]]
        logged_method = str(logged["method"])
        logged_predictor = str(logged["predictor"])
        # a log written before the confirming pairs were logged fired on one pair
        logged.setdefault("throw_start_confirm_pairs", 1)
        gz = h.get("ground_z_C_m")
        ground_z = None if gz is None else float(gz)
    except (KeyError, TypeError, ValueError, ConfigError) as exc:
        raise DataError(
            f"header lacks replay settings ({exc})", path=str(log.path), line=1
        ) from None
    m_name = method or logged_method
    p_name = predictor or logged_predictor
    try:
        pcfg = from_mapping(PipelineConfig, {**logged, "method": m_name, "predictor": p_name})
    except ConfigError as exc:
        if method is None and predictor is None:  # the logged settings themselves
            msg = f"header's pipeline settings: {exc}"
            raise DataError(msg, path=str(log.path), line=1) from None
        raise
    gmm = None
    if m_name == "gmm":
        if gmm_path is not None:
            gmm = load_gmm(gmm_path)
        elif h.get("gmm") is not None:
            gmm = ReachGmm.from_dict(h["gmm"], source=f"{log.path} (header)")
        else:
            gmm = load_gmm(None)
    est = build_estimator(pcfg, center, ground_z, gmm=gmm)
    names = {
        "method": m_name,
        "predictor": p_name,
        "logged_method": logged_method,
        "logged_predictor": logged_predictor,
    }
    return est, names


def _target_diff(
    lt: dict[str, Any], out: FrameOutcome
) -> tuple[np.ndarray | None, float | None, float | None, bool]:
    """(the logged target's position, |Δp| [m], Δt [s], identical) of one frame's logged
    target ``lt`` and replayed outcome ``out``; the differences ``None`` unless both have one."""
    lp = None if lt["position_m"] is None else np.asarray(lt["position_m"], dtype=float)
    rp = out.target_position_C_m
    if (lp is None) != (rp is None):
        return lp, None, None, False
    if lp is None or rp is None or out.target_t_s is None:
        return lp, None, None, True
    dp = float(np.linalg.norm(lp - rp))
    dt = float(out.target_t_s) - float(lt["t_s"])
    same = bool(np.array_equal(lp, rp) and float(lt["t_s"]) == out.target_t_s)
    return lp, dp, dt, same


def replay(
    log: LoadedLog,
    *,
    method: str | None = None,
    predictor: str | None = None,
    gmm_path: str | None = None,
) -> ReplayReport:
    """Re-run throw start, prediction and selection on a logged episode's measurements, at the
    ticks they were used, and compare the targets with the logged ones.

    With the logged settings (the defaults) the targets are reproduced exactly.

    Raises:
        DataError: the header lacks what a replay needs, or the log has no result line (an
            interrupted episode: the close time, and so the target "when the feet closed",
            is unknown).
        ConfigError / ArtifactError: an unknown method or predictor, a bad GMM file.
    """
    if log.result is None:
        raise DataError(
            "the log has no result line, so the episode did not finish writing it (interrupted "
            "or cut short); replay needs a complete log — record the throw again with "
            "`quadcatch catch --log`",
            path=str(log.path),
        )
    est, names = _replay_estimator(log, method, predictor, gmm_path)
    t_close = None if log.result is None else log.result.get("t_close_s")
    per: list[list[float | None]] = []
    n_log = n_rep = n_pres = 0
    max_dp = max_dt = 0.0
    exact = True
    final_l: dict[str, Any] | None = None
    final_r: dict[str, Any] | None = None
    for rec in log.frames:
        m = measurement_from_dict(rec["measurement"])
        t_now = float(rec["t_processed_s"])
        out = est.process(m, t_now)
        lt = rec["target"]
        lp, dp, dt, same = _target_diff(lt, out)
        rp = out.target_position_C_m
        n_log += lp is not None
        n_rep += rp is not None
        n_pres += (lp is None) != (rp is None)
        exact = exact and same
        if dp is not None and dt is not None:
            max_dp = max(max_dp, dp)
            max_dt = max(max_dt, abs(dt))
        per.append([t_now, dp, dt])
        if t_close is None or t_now <= float(t_close):
            if lp is not None:
                final_l = {"position_m": lp.tolist(), "t_s": float(lt["t_s"])}
            if rp is not None:
                final_r = {"position_m": rp.tolist(), "t_s": out.target_t_s}
    return ReplayReport(
        len(log.frames),
        n_log,
        n_rep,
        max_dp,
        max_dt,
        n_pres,
        exact,
        final_l,
        final_r,
        names,
        per,
    )
