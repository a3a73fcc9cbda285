"""Rerun recordings of the catching pipeline (``--rerun FILE.rrd`` of ``catch``, ``demo``, ``run``).

A :class:`PipelineRecording` writes one `Rerun <https://rerun.io>`_ recording (``.rrd``, opened
with ``rerun FILE.rrd``) with a single timeline, :data:`TIMELINE` — simulated time in the
simulator, the episode clock on hardware, in seconds. Everything is in the catch frame C
(x the way the belly faces, y left, z up, metres), logged under ``world/``:

``world/object/measurements``, ``world/object/covariance``
    every measurement so far (green: used by the predictor, grey: not used; a rejected one is
    an event with its reason) and its 3σ covariance ellipsoid from the sensor model, logged
    when the pipeline acted on it (capture + latency + processing).
``world/prediction/path``, ``world/prediction/catch_point``
    the predicted path from that moment for 0.6 s (from the estimator's fitted coefficients) and
    the catch point the selector chose, as they evolve frame by frame.
``world/robot/feet/desired``, ``world/robot/closed``, ``world/robot/feet/catch_target``
    the front feet the controller commands, at every control tick (1 kHz), 1 once the feet
    close (0 before), and the controller's (clipped, then frozen) catch target.
``world/camera``, ``world/camera/image``, ``world/camera/image/detection``
    the onboard camera's pose and intrinsics (a frustum in the 3D view), the RGB frame the
    locator saw with its detection box and centre. With perception that renders no frame (the
    simulator's oracle) there is no image: the image plane holds the measured centre (and, in
    simulation, the true centre) projected into the camera, and ``notes`` says so.
``events``
    text: the throw start, the first target, the closing, the result.

The simulator adds the truth through its observer (:mod:`quadcatch.sim.episode_recording`):
``world/object/true_path``, ``world/object/position``, ``world/robot/feet/true`` and
``world/contacts``. On hardware :meth:`PipelineRecording.live_hook` adds the measured feet
(``world/robot/feet/measured``) and moves the logging to a writer thread.

Per-tick data is buffered and sent as columns (``send_columns``) every
:attr:`PipelineRecording.flush_ticks` ticks: a per-tick ``log`` call costs ≈ 0.2 ms, which
would double an episode's run time. Rerun (``rerun-sdk``) is the optional extra ``viz``, imported
only when a recording is made; without it :func:`import_rerun` raises :class:`ConfigError`
naming ``pip install "quadcatch[viz]"``. The file is written where it is told (the commands
give a temporary sibling and rename it once complete, :func:`quadcatch.fileio.atomic_path`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from quadcatch.errors import ConfigError
from quadcatch.perception.frame import Frame
from quadcatch.perception.measurement import Locator, Measurement
from quadcatch.robot.go1_constants import FRONT_LEGS
from quadcatch.robot.interface import RobotState

if TYPE_CHECKING:
    from quadcatch.catching.controller import CatchController
    from quadcatch.catching.estimator import FrameOutcome
    from quadcatch.catching.pipeline import CatchPipeline

#: the live loop's per-tick hook (:data:`quadcatch.hardware.live.OnTick`)
OnTick = Callable[[Any], None]
#: the recording's one timeline: simulated time (the episode clock on hardware) [s]
TIMELINE = "episode_time"
#: how a missing Rerun SDK is fixed
VIZ_INSTALL = 'pip install "quadcatch[viz]"'
#: the commanded front feet (FR, FL) [m, C]
FEET_DESIRED = "world/robot/feet/desired"
#: the front feet (FR, FL) from the joint encoders and the trunk pose estimate [m, C]
FEET_MEASURED = "world/robot/feet/measured"
#: the covariance ellipsoids' size in standard deviations
COV_SIGMAS = 3.0
#: the camera frames are stored as JPEG of this quality (a raw 640×480 frame is 0.9 MB)
JPEG_QUALITY = 85
#: how far ahead the predicted path is drawn [s]
PATH_AHEAD_S = 0.6

_GREEN, _GREY, _RED, _CYAN, _YELLOW, _ORANGE = (
    (40, 200, 60), (150, 150, 150), (230, 40, 40), (0, 200, 255), (255, 220, 0), (255, 140, 0),
)  # fmt: skip


def import_rerun() -> ModuleType:
    """The ``rerun`` module, or :class:`ConfigError` (exit 2) saying how to install it."""
    try:
        import rerun
    except ImportError as exc:
        raise ConfigError(
            f"--rerun needs the Rerun SDK (rerun-sdk), which is not installed ({exc}); "
            f"install it with {VIZ_INSTALL}"
        ) from None
    return rerun


def default_blueprint(rr: ModuleType) -> object:
    """The viewer's layout: the 3D view of C beside the onboard camera, the closing over time
    and the events."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="catch frame C"),
            rrb.Vertical(
                rrb.Spatial2DView(origin="world/camera/image", name="onboard camera"),
                rrb.TimeSeriesView(origin="world/robot/closed", name="feet closed (1)"),
                rrb.TextLogView(origin="events", name="events"),
            ),
            column_shares=[2, 1],
        ),
        collapse_panels=False,
    )


def covariance_ellipsoid(cov: np.ndarray, sigmas: float = COV_SIGMAS) -> tuple[np.ndarray, Any]:
    """(half sizes (3,), rotation quaternion x, y, z, w) of the ``sigmas``-σ ellipsoid of a 3×3
    covariance (its principal axes: the eigenvectors, lengths ``sigmas``·√eigenvalue)."""
    from scipy.spatial.transform import Rotation

    c = 0.5 * (np.asarray(cov, float) + np.asarray(cov, float).T)
    w, v = np.linalg.eigh(c)
    if np.linalg.det(v) < 0:  # a proper rotation
        v[:, 0] = -v[:, 0]
    half = sigmas * np.sqrt(np.clip(w, 0.0, None))
    return half, Rotation.from_matrix(v).as_quat()


def predicted_path(
    prediction: dict[str, Any], t_from_s: float, ahead_s: float = PATH_AHEAD_S
) -> np.ndarray:
    """Points (N, 3) of a logged prediction (``FrameOutcome.prediction``: polynomial
    coefficients in τ = t − t0) from ``t_from_s`` for ``ahead_s``, cut where it passes behind
    the body (x < 0) or 0.7 m below C."""
    co = prediction["coefficients"]
    tau = (t_from_s - float(prediction["t0"])) + np.arange(0.0, ahead_s + 1e-9, 0.01)
    P = np.stack([np.polyval(co[k], tau) for k in ("x", "y", "z")], axis=1)
    out = (P[:, 0] < 0.0) | (P[:, 2] < -0.7)
    if out.any():
        P = P[: max(2, int(np.argmax(out)) + 1)]
    return P


class _TickColumns:
    """Per-tick values buffered for one ``send_columns`` call per :attr:`flush_ticks` ticks."""

    def __init__(self) -> None:
        self.t: list[float] = []
        self.rows: dict[str, list[Any]] = {}

    def add(self, t_s: float, **rows: object) -> None:
        self.t.append(t_s)
        for k, v in rows.items():
            self.rows.setdefault(k, []).append(v)

    def __len__(self) -> int:
        return len(self.t)

    def take(self) -> tuple[np.ndarray, dict[str, list[Any]]]:
        t, rows = np.asarray(self.t, float), self.rows
        self.t, self.rows = [], {}
        return t, rows


class _LocatorTap:
    """Passes every frame through to the pipeline's locator and hands (frame, measurement) to
    the recording; everything else is the locator's own."""

    def __init__(self, inner: Locator, recording: PipelineRecording) -> None:
        self._inner = inner
        self._recording = recording

    def locate(self, frame: Frame) -> Measurement:
        m = self._inner.locate(frame)
        self._recording.seen(frame, m)
        return m

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


class MeasuredFeet:
    """The front feet (FR, FL) in C from a measured state: the leg kinematics on the joint
    encoders, placed by the controller's own trunk pose estimate (IMU + rear-foot odometry,
    :class:`~quadcatch.estimation.trunk_pose.TrunkPoseEstimator`, reset on the first state
    with ``T_C_trunk0``)."""

    def __init__(self, T_C_trunk0: np.ndarray) -> None:
        from quadcatch.estimation.trunk_pose import TrunkPoseEstimator
        from quadcatch.robot import kinematics

        self._kin = kinematics
        self._pose = TrunkPoseEstimator(kinematics)
        self._T0 = np.asarray(T_C_trunk0, float)
        self._ready = False

    def __call__(self, state: RobotState) -> np.ndarray:
        if not self._ready:
            self._pose.reset(state, self._T0)
            self._ready = True
        R, p = self._pose.pose(state)
        q = np.asarray(state.q_rad, float)
        return np.array(
            [
                R @ self._kin.foot_position(leg, q[3 * i : 3 * i + 3]) + p
                for i, leg in enumerate(FRONT_LEGS)
            ]
        )


@dataclass(frozen=True)
class _ControllerView:
    """What a tick records of the controller: closed or not, when, on which centre, and the
    commanded front feet (FR, FL) [m, C]."""

    closed: bool
    t_close_s: float | None
    center: np.ndarray
    feet: np.ndarray

    @classmethod
    def of(cls, ctl: CatchController, t_s: float) -> _ControllerView:
        return cls(
            bool(ctl.closed),
            getattr(ctl, "t_close_s", None),
            np.array(ctl.center_C_m, dtype=float),
            np.array(list(ctl.feet_desired_C(t_s).values()), dtype=float),
        )


class PipelineRecording:
    """One Rerun recording of a catching pipeline (see the module docstring).

    Use: ``rec = PipelineRecording(path)``; ``rec.attach(pipeline)`` once the pipeline is built
    (it taps the locator to see each frame with its measurement); ``rec.on_tick(t, pipeline)``
    after every control tick; ``rec.close()`` writes the rest and closes the file.

    Args:
        path: the ``.rrd`` file to write.
        name: the recording's name in the viewer.
        flush_ticks: per-tick values are sent every this many ticks.
    """

    def __init__(self, path: str | Path, *, name: str = "quadcatch", flush_ticks: int = 500):
        self.rr = import_rerun()
        self.path = Path(path)
        self.flush_ticks = int(flush_ticks)
        rr = self.rr
        self.stream = rr.RecordingStream("quadcatch", send_properties=False)
        self.stream.set_log_time_enabled(False)  # one timeline: episode_time
        self.stream.set_log_tick_enabled(False)
        self.stream.save(str(self.path), default_blueprint=default_blueprint(rr))
        self.stream.send_recording_name(name)
        self.stream.log("world", rr.ViewCoordinates.FLU, static=True)  # C: x fwd, y left, z up
        self.style(FEET_DESIRED, _ORANGE)
        self._ticks = _TickColumns()
        self._pre = _TickColumns()
        self._t_last = 0.0
        self._n_out = 0
        self._points: list[np.ndarray] = []
        self._point_used: list[bool] = []
        self._halves: list[np.ndarray] = []
        self._quats: list[Any] = []
        self._pending: dict[float, Any] = {}  # frames seen by the locator, by capture time
        self._pinhole_logged = False
        self._box_shown = False  # a box is on the image: a later frame without one clears it
        self._closed_logged = False
        self._started_logged = False
        self._target_logged = False
        self.oracle_note = False
        self.t_s = 0.0
        self._open = True
        self._writer: Any = None
        self._writer_error: Exception | None = None
        self._queue: Any = None
        self._switch = 0.005

    # ------------------------------------------------------------------ set-up
    def attach(self, pipeline: CatchPipeline) -> None:
        """Tap ``pipeline``'s locator (frames and their measurements come to :meth:`seen`)."""
        pipeline.locator = _LocatorTap(pipeline.locator, self)
        self._n_out = len(pipeline.outcomes)

    def at(self, t_s: float) -> None:
        """Set the timeline to ``t_s`` for the next ``log`` calls."""
        self.t_s = float(t_s)
        self.stream.set_time(TIMELINE, duration=self.t_s)

    def log(self, entity: str, *archetypes: object, static: bool = False) -> None:
        """Log ``archetypes`` at ``entity`` (at the current time, or static)."""
        for a in archetypes:
            self.stream.log(entity, a, static=static)

    def event(self, t_s: float, text: str) -> None:
        """A line in ``events`` at ``t_s``."""
        self.at(t_s)
        self.log("events", self.rr.TextLog(text))

    def seen(self, frame: Frame, measurement: Measurement) -> None:
        """A frame the locator has just located (kept until the pipeline acts on it)."""
        self._pending[float(frame.t_capture_s)] = frame

    # ------------------------------------------------------------------ per tick
    def style(self, entity: str, colour: Sequence[int], radius_m: float = 0.012) -> None:
        """The colour and size of the points a per-tick column ``entity`` holds (static)."""
        self.log(entity, self.rr.Points3D.from_fields(radii=radius_m, colors=[colour]), static=True)

    def on_tick(
        self, t_s: float, pipeline: CatchPipeline, points: dict[str, np.ndarray] | None = None
    ) -> None:
        """After a control tick at ``t_s``: the new measurements, predictions and catch points
        (logged now), the commanded feet and the closing (buffered); ``points`` maps an entity
        to this tick's (n, 3) points in C (the feet as measured or simulated, the contacts…),
        buffered too (give every entity at every tick, with n = 0 when there is none)."""
        self.log_outcomes(pipeline)
        self._tick_row(float(t_s), _ControllerView.of(pipeline.controller, t_s), points or {})

    def _tick_row(self, t_s: float, ctl: _ControllerView, points: dict[str, np.ndarray]) -> None:
        self._t_last = t_s
        self._ticks.add(t_s, closed=1.0 if ctl.closed else 0.0, **{FEET_DESIRED: ctl.feet},
                        **points)  # fmt: skip
        if ctl.closed and not self._closed_logged:
            self._closed_logged = True
            t_close = t_s if ctl.t_close_s is None else float(ctl.t_close_s)
            c = ctl.center
            self.event(
                t_close, f"feet close on the catch point ({c[0]:+.3f}, {c[1]:+.3f}, {c[2]:+.3f}) m"
            )
            self.log(
                "world/robot/feet/catch_target",
                self.rr.Points3D([c], radii=0.02, colors=[_RED], labels=["frozen target"]),
            )
        if len(self._ticks) >= self.flush_ticks:
            self.flush()

    def log_outcomes(self, pipeline: CatchPipeline) -> None:
        """Log the pipeline's measurements, predictions and catch points not logged yet."""
        for out in pipeline.outcomes[self._n_out :]:
            self._outcome(out, pipeline.cfg.method)
        self._n_out = len(pipeline.outcomes)

    def live_hook(self, pipeline: CatchPipeline, T_C_trunk0: np.ndarray | None = None) -> OnTick:
        """The ``on_tick`` hook of :func:`quadcatch.hardware.live.run_live` /
        ``run_perception`` (each tick's state; None: no robot): what :meth:`on_tick` records,
        with the front feet as measured (joint encoders + the IMU and rear-foot pose estimate,
        from ``T_C_trunk0``) under ``world/robot/feet/measured``.

        The control loop only queues (the controller's closing state and commanded feet, the
        state, the new outcomes: a few µs); a writer thread does the logging, so that neither
        a camera frame's JPEG nor a column of ticks delays a 1 kHz tick (the safety watchdog
        trips at 10 ms). While it runs, the interpreter's thread switch interval is 1 ms
        (restored by :meth:`close`)."""
        import queue
        import sys
        import threading

        feet = MeasuredFeet(T_C_trunk0) if T_C_trunk0 is not None else None
        if feet is not None:
            self.style(FEET_MEASURED, _GREEN, 0.014)
        items: queue.SimpleQueue[Any] = queue.SimpleQueue()
        method = pipeline.cfg.method
        ctl = pipeline.controller
        seen = [len(pipeline.outcomes)]
        self._n_out = seen[0]

        def hook(state: RobotState | None) -> None:
            outs = pipeline.outcomes
            new = outs[seen[0] :] if len(outs) > seen[0] else ()
            seen[0] = len(outs)
            view = None if state is None else _ControllerView.of(ctl, float(state.t_s))
            items.put((state, new, view))

        def write() -> None:
            while (item := items.get()) is not None:
                if self._writer_error is not None:
                    continue  # drain: the error is raised by close()
                state, new, view = item
                try:
                    for out in new:
                        self._outcome(out, method)
                    if state is not None:
                        pts = {} if feet is None else {FEET_MEASURED: feet(state)}
                        self._tick_row(float(state.t_s), view, pts)
                except Exception as exc:  # re-raised by close(), in the owner's thread
                    self._writer_error = exc

        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch, 0.001))
        self._writer = threading.Thread(target=write, name="rerun-recording", daemon=True)
        self._queue = items
        self._writer.start()
        return hook

    def points_only(self, t_s: float, points: dict[str, np.ndarray]) -> None:
        """Per-tick points before there is a pipeline (the simulator's stand-up)."""
        self._t_last = float(t_s)
        self._pre.add(float(t_s), **points)
        if len(self._pre) >= self.flush_ticks:
            self._send(self._pre)

    def _outcome(self, out: FrameOutcome, method: str) -> None:
        rr = self.rr
        t = float(out.t_processed_s)
        self.at(t)
        m = out.measurement
        frame = self._pending.pop(float(m.t_capture_s), None)
        for k in [k for k in list(self._pending) if k < m.t_capture_s]:
            del self._pending[k]  # frames whose measurement never came (not expected)
        if out.throw_started and not self._started_logged:
            self._started_logged = True
            self.event(t, "throw start detected")
        if m.p_C_m is not None:
            self._points.append(np.asarray(m.p_C_m, float))
            self._point_used.append(bool(out.used))
            if m.cov_C_m2 is not None:
                half, q = covariance_ellipsoid(m.cov_C_m2)
            else:
                half, q = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
            self._halves.append(half)
            self._quats.append(q)
            colours = [_GREEN if u else _GREY for u in self._point_used]
            self.log(
                "world/object/measurements",
                rr.Points3D(np.array(self._points), radii=0.008, colors=colours),
            )
            self.log(
                "world/object/covariance",
                rr.Ellipsoids3D(
                    centers=np.array(self._points),
                    half_sizes=np.array(self._halves),
                    quaternions=[rr.Quaternion(xyzw=q) for q in self._quats],
                    colors=[(*c, 90) for c in colours],
                    fill_mode="MajorWireframe",
                ),
            )
        else:
            self.event(t, f"measurement rejected: {m.reason}")
        if out.prediction is not None:
            path = predicted_path(out.prediction, t)
            self.log("world/prediction/path", rr.LineStrips3D([path], radii=0.004, colors=[_CYAN]))
        if out.target_position_C_m is not None:
            p = np.asarray(out.target_position_C_m, float)
            self.log(
                "world/prediction/catch_point",
                rr.Points3D(
                    [p], radii=0.015, colors=[_YELLOW], labels=[f"catch at {out.target_t_s:.3f} s"]
                ),
            )
            if not self._target_logged:
                self._target_logged = True
                self.event(t, f"first catch point ({method}): t = {out.target_t_s:.3f} s")
        if frame is not None:
            self._camera(frame, m, out)

    def _camera(self, frame: Frame, m: Measurement, out: FrameOutcome | None) -> None:
        rr = self.rr
        K = frame.intrinsics
        T = np.asarray(frame.T_C_cam, float)
        self.log("world/camera", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
        if not self._pinhole_logged:
            self._pinhole_logged = True
            k = np.array([[K.fx, 0.0, K.ppx], [0.0, K.fy, K.ppy], [0.0, 0.0, 1.0]])
            self.log(
                "world/camera/image",
                rr.Pinhole(
                    image_from_camera=k,
                    resolution=[K.width, K.height],
                    camera_xyz=rr.ViewCoordinates.RDF,
                    image_plane_distance=0.4,
                ),
                static=True,
            )
        if frame.rgb is not None:
            image = rr.Image(np.ascontiguousarray(frame.rgb))
            self.log("world/camera/image", image.compress(jpeg_quality=JPEG_QUALITY))
        elif not self.oracle_note:
            self.oracle_note = True
            self.log(
                "notes",
                rr.TextDocument(
                    "This perception renders no camera image (the simulator's oracle: ground "
                    "truth through the sensor model). The image plane holds the measured centre "
                    "(green) and the true centre (white) projected into the camera instead of a "
                    "frame and a detection box."
                ),
                static=True,
            )
        box = getattr(m, "bbox_xyxy", None)
        if box is not None:
            conf = getattr(m, "confidence", None)
            label = m.source if conf is None else f"{m.source} {conf:.2f}"
            self.log(
                "world/camera/image/detection",
                rr.Boxes2D(
                    array=[list(box)],
                    array_format=rr.Box2DFormat.XYXY,
                    colors=[_RED],
                    labels=[label],
                ),
            )
            self._box_shown = True
        elif self._box_shown:  # clear a box of an earlier frame; nothing to clear otherwise
            self._box_shown = False
            self.log("world/camera/image/detection", rr.Clear(recursive=False))
        uv = self._pixels(frame, m)
        if uv:
            pts, colours, labels = zip(*uv, strict=True)
            self.log(
                "world/camera/image/centre",
                rr.Points2D(list(pts), radii=4.0, colors=list(colours), labels=list(labels)),
            )

    @staticmethod
    def _pixels(frame: Frame, m: Measurement) -> list[tuple[tuple[float, float], Any, str]]:
        """The measured centre (detector pixel, else projected) and the true centre (simulation)
        as pixels of the frame."""
        from quadcatch.perception.camera import project

        T = np.asarray(frame.T_C_cam, float)
        out: list[tuple[tuple[float, float], Any, str]] = []

        def proj(p_C: npt.ArrayLike) -> tuple[float, float] | None:
            pc = (np.asarray(p_C, float) - T[:3, 3]) @ T[:3, :3]
            if pc[2] <= 0.05:
                return None
            u, v = project(frame.intrinsics, pc)
            return (float(u), float(v)) if math.isfinite(u) and math.isfinite(v) else None

        if m.pixel_uv is not None:
            out.append(((float(m.pixel_uv[0]), float(m.pixel_uv[1])), _GREEN, m.source))
        elif m.p_C_m is not None and (uv := proj(m.p_C_m)) is not None:
            out.append((uv, _GREEN, f"{m.source} (projected)"))
        if frame.truth_p_C_m is not None and (uv := proj(frame.truth_p_C_m)) is not None:
            out.append((uv, (255, 255, 255), "true centre"))
        return out

    # ------------------------------------------------------------------ columns and closing
    def flush(self) -> None:
        """Send the buffered per-tick values."""
        self._send(self._pre)
        self._send(self._ticks)

    def _send(self, buffer: _TickColumns) -> None:
        if not len(buffer):
            return
        rr = self.rr
        t, rows = buffer.take()
        for key, values in rows.items():
            if key == "closed":
                self.stream.send_columns(
                    "world/robot/closed",
                    [rr.TimeColumn(TIMELINE, duration=t)],
                    rr.Scalars.columns(scalars=np.asarray(values, float)),
                )
            else:
                self.send_point_column(key, t, values)

    def send_point_column(self, entity: str, t: np.ndarray, points: Sequence[np.ndarray]) -> None:
        """Points3D at ``entity``, ``points[i]`` (n_i, 3) at time ``t[i]``, as one column."""
        rr = self.rr
        counts = [int(np.asarray(p).reshape(-1, 3).shape[0]) for p in points]
        flat = (
            np.concatenate([np.asarray(p, float).reshape(-1, 3) for p in points])
            if sum(counts)
            else np.zeros((0, 3))
        )
        cols = rr.Points3D.columns(positions=flat).partition(counts)
        self.stream.send_columns(entity, [rr.TimeColumn(TIMELINE, duration=t)], cols)

    def close(self, result: dict[str, Any] | None = None) -> None:
        """Send what is buffered (and a line with the result), then finish the file."""
        if not self._open:
            return
        self._open = False
        if self._writer is not None:  # the live hook's thread: drain its queue first
            import sys

            self._queue.put(None)
            self._writer.join()
            sys.setswitchinterval(self._switch)
            if self._writer_error is not None:
                self.stream.disconnect()
                raise self._writer_error
        self.flush()
        if result is not None:
            ok = result.get("success")
            text = "caught" if ok else f"missed ({result.get('reason')})" if ok is False else ""
            self.event(max(self.t_s, self._t_last), f"result: {text or result}")
        self.stream.flush()
        self.stream.disconnect()
