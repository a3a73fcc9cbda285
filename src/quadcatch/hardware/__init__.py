"""Hardware adapters: the RealSense D455 (``Camera``; also a recording played back) and the Go1
over Unitree's legged SDK (``Robot``), the clock they share, the camera mount, and the live loops
(``quadcatch run``).

Neither ``pyrealsense2`` nor the SDK binding (``pip install 'quadcatch[go1]'``) is imported here;
each is imported when a camera or robot is opened, with a message saying how to install it when
it is missing. See ``docs/hardware.md``.
"""

from quadcatch.hardware.calibration import CameraMount
from quadcatch.hardware.clock import ClockMapper, ClockMapperConfig, EpisodeClock
from quadcatch.hardware.go1_lowlevel import Go1Config, Go1LowLevelRobot
from quadcatch.hardware.realsense import CameraHealth, RealSenseCamera, RealSenseConfig
from quadcatch.hardware.realsense_sources import RecordingSource
from quadcatch.hardware.software_d455 import SoftwareD455

__all__ = [
    "CameraHealth",
    "CameraMount",
    "ClockMapper",
    "ClockMapperConfig",
    "EpisodeClock",
    "Go1Config",
    "Go1LowLevelRobot",
    "RealSenseCamera",
    "RealSenseConfig",
    "RecordingSource",
    "SoftwareD455",
]
