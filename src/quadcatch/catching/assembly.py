"""The catching pipeline assembled from its settings and a rig — the one way the simulator and a
real robot build it.

:func:`build_pipeline` takes the catching settings (:class:`~quadcatch.catching.settings.
CatchSettings`: method, predictor, controller, threshold, GMM, processing time) and a
:class:`~quadcatch.robot.rig.Rig` (the catch frame, the workspace, the kneeling hold: the
simulated world, or the shipped :class:`~quadcatch.robot.rig.ModelRig` on a real Go1), plus the
camera and the locator. :func:`log_header` is the one episode-log header both write; it stores
the settings whole, and ``quadcatch replay`` reads them back.
"""

from __future__ import annotations

from typing import Any

from quadcatch.catching.controller import CatchController
from quadcatch.catching.episode_log import EpisodeLog
from quadcatch.catching.estimator import CatchEstimator, Estimator
from quadcatch.catching.estimator import build_estimator as _estimator
from quadcatch.catching.pipeline import CatchPipeline, PipelineConfig
from quadcatch.catching.reach_gmm import gmm_json
from quadcatch.catching.settings import CatchSettings
from quadcatch.config import to_dict
from quadcatch.perception.frame import Camera
from quadcatch.perception.measurement import Locator
from quadcatch.robot.rig import Rig


def ground_z_C(rig: Rig) -> float:
    """The floor's height in C (the floor is the world plane z = 0; C is z-up) [m]."""
    return -float(rig.T_world_C[2, 3])


def build_estimator(pcfg: PipelineConfig, rig: Rig) -> CatchEstimator:
    """Predictor + catch-point selector + release trigger of ``pcfg`` on ``rig``'s workspace
    (:func:`quadcatch.catching.estimator.build_estimator` on the rig's centre and floor)."""
    return _estimator(pcfg, rig.workspace.nominal_center_C, ground_z_C(rig))


def build_pipeline(
    settings: CatchSettings,
    rig: Rig,
    camera: Camera,
    locator: Locator,
    log: EpisodeLog | None = None,
    estimator: Estimator | None = None,
) -> CatchPipeline:
    """The :class:`CatchPipeline` of ``settings``: ``estimator`` (default :func:`build_estimator`),
    the controller on the rig's workspace and kneeling hold, the camera and the locator (a YOLO
    locator gets the estimator's predictor to crop and gate around the predicted pixel)."""
    pcfg = settings.pipeline
    if estimator is None:
        estimator = build_estimator(pcfg, rig)
    controller = CatchController(settings.controller_config, rig.workspace, rig.kneel_hold_command)
    predictor = getattr(estimator, "predictor", None)
    if hasattr(locator, "predictor") and predictor is not None:
        locator.predictor = predictor
    reset = getattr(locator, "reset", None)
    if callable(reset):
        reset()
    return CatchPipeline(camera, locator, estimator, controller, pcfg, log=log)


def log_header(
    settings: CatchSettings,
    rig: Rig,
    *,
    seed: int | None,
    episode: dict[str, Any] | None = None,
    **extra: object,
) -> dict[str, Any]:
    """The episode-log header (what ``quadcatch replay`` needs): the run's settings under
    ``episode`` (a simulated episode's whole config; default the catching settings), the
    catching settings whole under ``catch``, the pipeline's and the controller's configs made
    from them, the nominal centre, the floor's height in C, the GMM; then ``extra`` (the throw of
    a simulated episode, the hardware of a live run)."""
    pcfg = settings.pipeline
    return {
        "seed": None if seed is None else int(seed),
        "episode": settings.to_dict() if episode is None else episode,
        "catch": settings.to_dict(),
        "pipeline": to_dict(pcfg),
        "controller": to_dict(settings.controller_config),
        "center_C_m": rig.workspace.nominal_center_C.tolist(),
        "ground_z_C_m": ground_z_C(rig),
        "gmm": gmm_json(pcfg.gmm_path) if pcfg.method == "gmm" else None,
        **extra,
    }
