"""Tracks of observed positions (``t,x,y,z`` CSV rows) and their replay, row by row, through the
pipeline's own estimator (throw-start trigger with its confirming pairs, predictor, catch-point
selector; :func:`quadcatch.catching.estimator.build_estimator`) — the library half of
``quadcatch predict``.

CSV format: one row per observation, ``t,x,y,z`` (absolute seconds on the episode clock,
metres in C). Blank lines and lines starting with ``#`` are ignored; one header line ``t,x,y,z``
is allowed before the first row. Times must increase strictly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from quadcatch.catching.estimator import CatchEstimator
from quadcatch.catching.selection import CatchTarget
from quadcatch.errors import DataError
from quadcatch.estimation.ballistic import BallisticPredictor
from quadcatch.estimation.protocols import Predictor
from quadcatch.fileio import input_problem
from quadcatch.perception.measurement import Measurement


@dataclass(frozen=True)
class Track:
    """Observed positions: ``t_s`` (N,), ``p_C_m`` (N, 3), ``lines`` (N,) their line numbers."""

    t_s: np.ndarray
    p_C_m: np.ndarray
    lines: tuple[int, ...]
    path: str | None = None

    def __len__(self) -> int:
        return int(self.t_s.shape[0])


def parse_track(text: str, path: str | None = None) -> Track:
    """Parse ``t,x,y,z`` rows; a malformed row raises :class:`DataError` with its row number."""
    ts: list[float] = []
    ps: list[list[float]] = []
    lines: list[int] = []
    seen_data = False
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if not seen_data and [f.lower() for f in fields] == ["t", "x", "y", "z"]:
            seen_data = True  # the header
            continue
        seen_data = True
        if len(fields) != 4:
            raise DataError(
                f"row {lineno}: expected 4 comma-separated numbers t,x,y,z, got {len(fields)} "
                f"field(s): {line!r}",
                path=path,
                line=lineno,
            )
        try:
            vals = [float(f) for f in fields]
        except ValueError:
            raise DataError(
                f"row {lineno}: t,x,y,z must be numbers, got {line!r}", path=path, line=lineno
            ) from None
        if not all(math.isfinite(v) for v in vals):
            raise DataError(
                f"row {lineno}: t,x,y,z must be finite (no nan/inf), got {line!r}",
                path=path,
                line=lineno,
            )
        if ts and vals[0] <= ts[-1]:
            raise DataError(
                f"row {lineno}: time {vals[0]} s does not increase (previous row: {ts[-1]} s); "
                "rows must be in capture order",
                path=path,
                line=lineno,
            )
        ts.append(vals[0])
        ps.append(vals[1:])
        lines.append(lineno)
    if not ts:
        raise DataError("no data rows (expected lines like 0.033,1.85,0.01,0.42)", path=path)
    track = Track(np.array(ts), np.array(ps, dtype=float).reshape(-1, 3), tuple(lines), path)
    check_units(track)
    return track


#: the largest distance from C a track's typical row may have [m] (the predictor refuses points
#: beyond it: the D455 ranges ≈ 6 m) and the longest typical step between rows [s] (a camera
#: frames at 30–90 Hz: 11–33 ms)
TRACK_RANGE_MAX_M = 20.0
TRACK_STEP_MAX_S = 1.0


def check_units(track: Track) -> None:
    """Refuse a track whose rows are, as a whole, in the wrong units — positions in millimetres
    (a median distance from C beyond :data:`TRACK_RANGE_MAX_M`) or times in milliseconds (a
    median step beyond :data:`TRACK_STEP_MAX_S`) — which would otherwise give "no prediction"
    without a reason. A single absurd row is not refused here: it is an outlier, which the
    predictor's gate rejects with its reason.

    Raises:
        DataError: naming the file, the median and the fix.
    """
    p = track.p_C_m
    r = float(np.median(np.hypot(np.hypot(p[:, 0], p[:, 1]), p[:, 2])))  # no overflow at 1e200
    if r > TRACK_RANGE_MAX_M:
        hint = (
            " — are they in millimetres? x,y,z are metres in C: divide them by 1000"
            if r / 1000.0 <= TRACK_RANGE_MAX_M
            else "; x,y,z are metres in the catch frame C"
        )
        raise DataError(
            f"the rows lie a median {r:g} m from the catch frame's origin, beyond the "
            f"{TRACK_RANGE_MAX_M:g} m a camera on the robot sees{hint}",
            path=track.path,
        )
    if len(track) >= 2:
        dt = float(np.median(np.diff(track.t_s)))
        if dt > TRACK_STEP_MAX_S:
            hint = (
                " — are the times in milliseconds? t is in seconds: divide it by 1000"
                if dt / 1000.0 <= TRACK_STEP_MAX_S
                else "; t is in seconds"
            )
            raise DataError(
                f"the rows are a median {dt:g} s apart, more than the {TRACK_STEP_MAX_S:g} s "
                f"between a camera's frames{hint}",
                path=track.path,
            )


def read_track(path: str | Path) -> Track:
    """Read a track CSV; missing or malformed files raise :class:`DataError`."""
    p = Path(path)
    problem = input_problem(p)  # a FIFO would block the read, a device never end it
    if problem is not None and problem != "does not exist":
        raise DataError(f"the track file {problem}", path=str(p))
    try:
        text = p.read_text(encoding="utf-8-sig")  # a spreadsheet's byte-order mark is not data
    except FileNotFoundError:
        raise DataError("track file does not exist", path=str(p)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"cannot read the track file: {exc}", path=str(p)) from None
    return parse_track(text, str(p))


def write_track(
    path: str | Path, t_s: npt.ArrayLike, p_C_m: npt.ArrayLike, header: str = ""
) -> Path:
    """Write ``t,x,y,z`` rows (6 decimals: µs and µm), with optional ``#`` comment lines."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    out = [f"# {line}" for line in header.splitlines()] + ["t,x,y,z"]
    for t, q in zip(np.asarray(t_s, dtype=float), np.asarray(p_C_m, dtype=float), strict=True):
        out.append(f"{t:.6f},{q[0]:.6f},{q[1]:.6f},{q[2]:.6f}")
    p.write_text("\n".join(out) + "\n")
    return p


@dataclass
class RowResult:
    """What one row did: fed to the predictor or not, and the target right after it."""

    t_s: float
    started: bool
    used: bool
    n_used: int
    target: CatchTarget


@dataclass
class TrackReplay:
    """The replay of a whole track (see :func:`replay_track`)."""

    track: Track
    rows: list[RowResult]
    predictor: Predictor
    target: CatchTarget
    t_now_s: float
    throw_start_t_s: float | None
    used: list[bool] = field(default_factory=list)

    def first_points_predictor(self, n: int = 3) -> BallisticPredictor | None:
        """A predictor of the same kind fitted to the first ``n`` used rows only (the paper's
        Fig. 5 "from the first 3 points"); None when fewer rows were used or the predictor is a
        user's (its settings are its own)."""
        idx = [i for i, u in enumerate(self.used) if u][:n]
        if len(idx) < n or not isinstance(self.predictor, BallisticPredictor):
            return None
        pred = type(self.predictor)(self.predictor.cfg)
        for i in idx:
            pred.update(float(self.track.t_s[i]), self.track.p_C_m[i])
        return pred if pred.ready else None


def replay_track(track: Track, estimator: CatchEstimator) -> TrackReplay:
    """Feed a track row by row through ``estimator`` — the pipeline's (:func:`~quadcatch.
    catching.estimator.build_estimator`), so its trigger waits for the same confirming pairs and
    feeds the confirming rows to the fit — each row a measurement captured and usable at its
    time.

    "Now" for each row's target is that row's time; the final target is evaluated at the last
    row's time. ``used`` is the final membership of each row in the fit (a row accepted early
    can be dropped later as an outlier).
    """
    rows: list[RowResult] = []
    for t, p in zip(track.t_s, track.p_C_m, strict=True):
        m = Measurement(float(t), float(t), np.asarray(p, dtype=float), source="csv")
        out = estimator.process(m, float(t))
        target = (
            CatchTarget(out.target_position_C_m, out.target_t_s)
            if out.target_position_C_m is not None
            else CatchTarget.none(out.target_reason or "no_prediction")
        )
        rows.append(RowResult(float(t), out.throw_started, out.used, estimator.predictor.n_used,
                              target))  # fmt: skip
    t_now = float(track.t_s[-1])
    pred = estimator.predictor
    final = rows[-1].target if rows else CatchTarget.none("no_prediction")
    in_fit = set(pred.accepted_times()) if hasattr(pred, "accepted_times") else set()
    used_final = [float(t) in in_fit for t in track.t_s]
    fired = getattr(estimator.throw_start, "t_fired_s", None)
    return TrackReplay(track, rows, pred, final, t_now, fired, used_final)
