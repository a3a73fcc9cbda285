"""quadcatch — a Unitree Go1 stands on its rear legs and catches a thrown object between its
front feet (after Schakkal, Bellegarda & Ijspeert, "Dynamic Object Catching with Quadruped Robot
Front Legs", EPFL).

The pipeline, in folders: :mod:`quadcatch.perception` → :mod:`quadcatch.estimation` →
:mod:`quadcatch.catching` → control, with :mod:`quadcatch.standup`, :mod:`quadcatch.sim` and
:mod:`quadcatch.hardware` beside them.
"""

from __future__ import annotations

__version__ = "0.1.0"

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.catching.selection import (
    CatchTarget,
    GmmMaxLikelihood,
    MinDistanceToCenter,
    PlaneIntersection,
    SearchHorizon,
    make_selector,
)
from quadcatch.errors import (
    ArtifactError,
    ConfigError,
    DataError,
    HardwareError,
    InputError,
    InvalidMeasurement,
    ModelError,
    NotReadyError,
    QuadcatchError,
    SafetyError,
)
from quadcatch.estimation.ballistic import (
    BallisticPredictor,
    PredictorConfig,
    make_predictor,
)
from quadcatch.estimation.throw_start import ThrowStartDetector
from quadcatch.perception.camera import (
    CameraPose,
    Intrinsics,
    deproject,
    deproject_batch,
    project,
)
from quadcatch.perception.measurement import Measurement
from quadcatch.perception.sensor_model import SensorConfig, SensorModel

__all__ = [
    "ArtifactError",
    "BallisticPredictor",
    "CameraPose",
    "CatchTarget",
    "ConfigError",
    "DataError",
    "GmmMaxLikelihood",
    "HardwareError",
    "InputError",
    "Intrinsics",
    "InvalidMeasurement",
    "Measurement",
    "MinDistanceToCenter",
    "ModelError",
    "NotReadyError",
    "PlaneIntersection",
    "PredictorConfig",
    "QuadcatchError",
    "ReachGmm",
    "SafetyError",
    "SearchHorizon",
    "SensorConfig",
    "SensorModel",
    "ThrowStartDetector",
    "__version__",
    "deproject",
    "deproject_batch",
    "make_predictor",
    "make_selector",
    "project",
]
