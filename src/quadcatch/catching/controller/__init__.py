"""The catching controller: Cartesian PD of the two front feet around the catch point, closing
when the object is about to arrive (seed paper Sec. III-D2).

Per front leg, at every 1 kHz tick (paper Eq. for the catching torque)::

    τ = J(q)ᵀ [K_p (p_d − p) − K_d v] − K_d,joint q̇

with ``p`` the foot position and ``v = J(q) q̇`` its velocity, both in the trunk frame (the
"leg frame" of the paper up to a constant translation, which the PD does not see), ``K_p = 400 I``,
``K_d = 8 I``, ``K_d,joint = I``. The desired feet are ``p_d = (x_c, y_c ± y_opened, z_c)`` around
the catch point ``(x_c, y_c, z_c)`` while open and ``(x_c, y_c ± y_closed, z_c)`` once closed;
the left foot takes ``+``, the right foot ``−`` (y is to the left in C).

The catch point lives in the world-fixed catch frame C; the trunk sways and pitches, so each tick
maps it into the trunk frame with the *current* trunk pose, estimated from measured state only (what
a real Go1 also has): the orientation from the IMU (referenced to C at reset), the position from
the rear feet, which stay on the ground — legged odometry through the rear-leg kinematics.

Closing: ``t_remain = t_catch − t`` is checked on **every** tick with the latest target (frames are
33 ms apart, the catch tolerates about ±15 ms), and once ``t_remain < t_thresh`` the feet close and
the target freezes. The paper found ``t_thresh = 0.15 s`` by experiment on its robot; ours comes
from the same kind of experiment on our simulated robot (``quadcatch tune t-thresh``, objects A–C)
and is :data:`quadcatch.catching.presets.T_THRESH_TUNED_S`; the paper's published value stays
selectable (:func:`quadcatch.catching.settings.parse_t_thresh` ``("published")``).

Torques are clamped to the Go1's limits; the rear legs keep the kneeling hold given by a callable
(the simulator's or the hardware's ``kneel_hold_command``).

Beyond the paper (all off by default in :class:`CatchControllerConfig`, which is the paper's law),
each behaviour is a part of the core (:class:`ControllerParts`, one module each):

========================  ===================================================================
module                    what
========================  ===================================================================
:mod:`.core`              the trunk pose, the PD law, the torque clamp, the rear hold
:mod:`.gaps`              the feet's half-gap: open (width-aware), staged, closed (smoothstep)
:mod:`.closing`           the closing rule: ``t_thresh``, or the time to contact
:mod:`.centre`            the open feet's glide, the closed centre (offset, give-way, hold move),
                          the fall matched to the object's
:mod:`.staged`            the staged close: wait at the faces, squeeze at the first touch
:mod:`.hold`              the squeeze relaxed to a holding force
:mod:`.joints`            the rear legs' hold, the joint limits kept
:mod:`.parts`             which parts a configuration switches on
:mod:`.target`            the episode's target and the close's progress, which the parts read
========================  ===================================================================

The named configurations (``paper``, ``squeeze``, ``catch``, the default ``width``) and the
threshold presets are in :mod:`quadcatch.catching.presets`; the trunk-pose estimate the law uses
is :mod:`quadcatch.estimation.trunk_pose`.
"""

from quadcatch.catching.controller.core import CatchController
from quadcatch.catching.controller.parts import ControllerParts
from quadcatch.catching.controller.target import ControllerStatus, TargetState
from quadcatch.catching.controller_config import CatchControllerConfig

__all__ = [
    "CatchController",
    "CatchControllerConfig",
    "ControllerParts",
    "ControllerStatus",
    "TargetState",
]
