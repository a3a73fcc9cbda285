"""The thrower: aims from the robot's workspace, a drag-aware release velocity, the hand phase.

A throw (CONTRACT "Throws") is planned in the catch frame C and then played in the world:

1. **Aim** — :func:`aim_point` turns a preset into a point in C from the robot's
   :class:`~quadcatch.robot.workspace.Workspace` (never typed in): ``center`` = the nominal centre
   between the front feet; ``low`` = :data:`~quadcatch.conventions.LOW_AIM_BELOW_SHOULDER_M`
   below the shoulder on the catch plane ``x = x_offset``; ``left`` / ``right`` / ``up`` =
   :data:`~quadcatch.conventions.AIM_INSET_M` inside the closed-feet workspace on the catch plane
   (``workspace.bounds``: the reachable y and z intervals through the catch-plane point at the
   nominal centre's height); or an explicit ``"x,y,z"``.
2. **Draws** (:func:`plan_throw`, one :class:`numpy.random.Generator`, fixed order): flight time
   ``T ~ U(T0 − w, T0 + w)``; release height above the ground ``~ U(h_lo, h_hi)``; the target =
   aim + N(0, σ_aim²) per axis; release jitter N(0, σ_t²) on the nominal release time and
   N(0, σ_p²) per axis on the release point; last, the orientation and spin at release from the
   throw style (:mod:`quadcatch.sim.thrower.style`: ``lab`` by default — aligned with a 10°
   scatter and ≈ 0.5 rev/s of backspin; ``tumbling`` — a uniformly random orientation spinning
   at N(0, 2²) rev/s about a random axis).
3. **Release velocity** — the velocity that takes the object from the actual release point to the
   target in exactly ``T`` *with air drag and the drawn spin*: Newton's method (chord variant,
   finite-difference Jacobian) on a free-flight simulation of the same object in MuJoCo with the
   world's timestep, integrator and gravity (:class:`FlightModel`), started from the no-drag
   ballistic guess ``v0 = (p_target − p0 − ½ g T²) / T`` (Eq. (8)–(10) of the seed paper solved
   for v0). With scatter off the simulated object is on the aim point at ``release_t + T`` to
   numerical precision; the jitter moves the release, never the arrival statistics, so arrivals
   scatter by σ_aim around the aim (drag with spin changes them by ≲ 1 mm, see the docs).
4. **Hand phase** (:class:`Thrower`) — for ``hand_phase_s`` before release a kinematic hand (the
   scene's mocap bodies) carries the object along a circular arc of radius ``arm_radius_m``
   (an underarm swing about the shoulder) whose tangent at release is the release velocity, with
   speed ``|v0| (τ / T_h)^k``; it gives the throw-start detector a slow, non-ballistic motion to
   reject. At ``release_t`` the object's free joint receives the planned position, orientation,
   velocity and spin; the hand follows through and stops.

``arrival_point`` is where the object's true (simulated) path crosses the catch plane
``x = conventions.X_OFFSET_M`` after release.
"""

from __future__ import annotations

from quadcatch.sim.thrower.flight import (
    FlightModel,
    path_position_at,
    plane_crossing,
    set_free_state,
)
from quadcatch.sim.thrower.hand import (
    ARM_BODY,
    HAND_BODY,
    PERSON_BODY,
    HandArc,
    HandPose,
    Thrower,
    look_quat,
)
from quadcatch.sim.thrower.plan import (
    ARM_LENGTH_M,
    ThrowConfig,
    ThrowPlan,
    aim_point,
    plan_throw,
)
from quadcatch.sim.thrower.style import (
    aligned_rotation,
    attitude_statistics,
    draw_release_attitude,
    pinch_face_angle_deg,
    pinch_face_angles_deg,
    random_quat,
    resolve_throw_style,
)

__all__ = [
    "ARM_BODY",
    "ARM_LENGTH_M",
    "HAND_BODY",
    "PERSON_BODY",
    "FlightModel",
    "HandArc",
    "HandPose",
    "ThrowConfig",
    "ThrowPlan",
    "Thrower",
    "aim_point",
    "aligned_rotation",
    "attitude_statistics",
    "draw_release_attitude",
    "look_quat",
    "path_position_at",
    "pinch_face_angle_deg",
    "pinch_face_angles_deg",
    "plan_throw",
    "plane_crossing",
    "random_quat",
    "resolve_throw_style",
    "set_free_state",
]
