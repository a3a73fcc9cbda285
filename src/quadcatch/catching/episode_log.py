"""Episode logs (JSON lines): the writer (:class:`EpisodeLog`) and the reader (:func:`read_log`);
their replay through estimation and selection is :mod:`quadcatch.catching.replay`.

A log is one JSON object per line, each with a ``"type"``:

* ``header`` (first line): format name and version, the pipeline configuration, the nominal
  centre, the embedded reach GMM (if any), the processing time, the episode's seed/config;
* ``frame``: per measurement, in the order it became usable — the measurement (capture and usable
  times, point, covariance or rejection reason), the tick time it was processed at, whether the
  throw had started and whether the predictor used it, the prediction (``t0``, coefficients,
  number of points) and the target (position in C, time, or the reason there was none);
* ``tick``: per 1 kHz tick — time, closed flag, time remaining, the catch point, and the command
  sent (``q_des``, ``dq_des``, ``kp``, ``kd``, ``tau_ff``, 12 each);
* ``result`` (last line): the episode's outcome.

Floats are written with Python's shortest round-trip repr, so a replay with the same settings
reproduces the logged targets exactly (:func:`quadcatch.catching.replay.replay`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from quadcatch.errors import DataError
from quadcatch.fileio import input_problem
from quadcatch.perception.measurement import measurement_dict, measurement_from_dict

if TYPE_CHECKING:
    from quadcatch.catching.controller import CatchController
    from quadcatch.catching.estimator import FrameOutcome
    from quadcatch.robot.interface import JointCommand

LOG_FORMAT = "quadcatch-episode-log"
LOG_VERSION = 1


def _clean(obj: object) -> object:
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        return _clean(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


class EpisodeLog:
    """Writes one episode's JSON-lines log.

    Args:
        path: the file to write (overwritten).
        header: JSON-able description of the run (pipeline config, centre, GMM, seed...).
        ticks: also log every tick's command (≈ 1 kB per tick).
    """

    def __init__(self, path: str | Path, header: dict[str, Any], ticks: bool = True) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh: IO[str] | None = self.path.open("w", encoding="utf-8")
        self._ticks = ticks
        self._write({"type": "header", "format": LOG_FORMAT, "version": LOG_VERSION, **header})

    def _write(self, rec: dict[str, Any]) -> None:
        if self._fh is None:
            raise ValueError(f"episode log {self.path} is closed")
        self._fh.write(json.dumps(_clean(rec), allow_nan=False) + "\n")

    def frame(self, out: FrameOutcome) -> None:
        self._write(
            {
                "type": "frame",
                "t_processed_s": out.t_processed_s,
                "measurement": measurement_dict(out.measurement),
                "throw_started": out.throw_started,
                "used": out.used,
                "prediction": out.prediction,
                "target": out.target_dict(),
            }
        )

    def tick(self, t_s: float, controller: CatchController, cmd: JointCommand) -> None:
        if not self._ticks:
            return
        tr = controller.t_remain_s(t_s)
        self._write(
            {
                "type": "tick",
                "t_s": t_s,
                "closed": controller.closed,
                "t_remain_s": tr,
                "center_C_m": controller.center_C_m.tolist(),
                "q_des": cmd.q_des_rad.tolist(),
                "dq_des": cmd.dq_des_rad_s.tolist(),
                "kp": cmd.kp_nm_rad.tolist(),
                "kd": cmd.kd_nms_rad.tolist(),
                "tau_ff": cmd.tau_ff_nm.tolist(),
            }
        )

    def result(self, result: dict[str, Any]) -> None:
        """The last line: the outcome (a ``type`` of its own, e.g. a live run's ``"summary"``,
        is kept as ``kind``: the record stays a ``result`` that :func:`read_log` reads)."""
        rec = dict(result)
        if "type" in rec:
            rec["kind"] = rec.pop("type")
        self._write({"type": "result", **rec})

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


@dataclass(frozen=True)
class LoadedLog:
    """A log read back: its header, frame records, tick records and result (if any)."""

    path: Path
    header: dict[str, Any]
    frames: list[dict[str, Any]]
    ticks: list[dict[str, Any]]
    result: dict[str, Any] | None


def read_log(path: str | Path) -> LoadedLog:
    """Read and validate an episode log.

    Raises:
        DataError: a missing, empty, truncated or foreign file, or a malformed line (named with
            its line number).
    """
    p = Path(path)
    problem = input_problem(p)
    if problem is not None:
        raise DataError(
            f"episode log {problem}; write one with `quadcatch catch --log FILE`", path=str(p)
        )
    try:
        return _read_log(p)
    except UnicodeDecodeError:
        raise DataError(
            "not a text file (an episode log is JSON lines); give a file written by "
            "`quadcatch catch --log`",
            path=str(p),
        ) from None


def _read_log(p: Path) -> LoadedLog:
    header: dict[str, Any] | None = None
    frames: list[dict[str, Any]] = []
    ticks: list[dict[str, Any]] = []
    result: dict[str, Any] | None = None
    with p.open(encoding="utf-8", errors="strict") as fh:
        for lineno, line in enumerate(fh, start=1):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError as exc:
                raise DataError(f"not a JSON line ({exc.msg})", path=str(p), line=lineno) from None
            if not isinstance(rec, dict) or "type" not in rec:
                raise DataError(
                    "a log line must be an object with a 'type'", path=str(p), line=lineno
                )
            kind = rec["type"]
            if lineno == 1 or header is None:
                if kind != "header" or rec.get("format") != LOG_FORMAT:
                    raise DataError(
                        f"not a quadcatch episode log (first line must be a '{LOG_FORMAT}' header)",
                        path=str(p),
                        line=lineno,
                    )
                if rec.get("version") != LOG_VERSION:
                    raise DataError(
                        f"log version {rec.get('version')!r} is not supported (expected "
                        f"{LOG_VERSION})",
                        path=str(p),
                        line=lineno,
                    )
                header = rec
                continue
            if kind == "frame":
                _check_frame(rec, p, lineno)
                frames.append(rec)
            elif kind == "tick":
                ticks.append(rec)
            elif kind == "result":
                result = rec
            else:
                raise DataError(f"unknown record type {kind!r}", path=str(p), line=lineno)
    if header is None:
        raise DataError("empty episode log", path=str(p))
    return LoadedLog(p, header, frames, ticks, result)


def _check_frame(rec: dict[str, Any], p: Path, lineno: int) -> None:
    try:
        float(rec["t_processed_s"])
        measurement_from_dict(rec["measurement"])
        tgt = rec["target"]
        if tgt["position_m"] is not None and len(tgt["position_m"]) != 3:
            raise ValueError("target position must have 3 numbers")
    except (KeyError, TypeError, ValueError) as exc:
        raise DataError(
            f"malformed frame record ({type(exc).__name__}: {exc})", path=str(p), line=lineno
        ) from None
