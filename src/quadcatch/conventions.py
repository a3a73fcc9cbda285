"""The conventions every part of quadcatch shares, written once (the project's CONTRACT).

Frames
------
* **C, the catch frame** — fixed in the world, set when an episode starts: origin at the
  midpoint of the two front abduction (hip) joints in the kneeling pose; z against gravity; x the
  horizontal direction the belly faces; y to the left (right-handed). Every position in a CSV,
  JSON file, GMM file, plot or log is in C, in metres. The predictor assumes gravity along −z,
  which is why C is world-fixed and not attached to the pitched, swaying trunk.
* **Camera optical frame** — as librealsense: x right, y down, z forward (depth).
* **Hip/leg frames** — the Cartesian PD maps targets from C into each front leg's frame with the
  current trunk pose.
* The seed paper's ``x_offset = 0.25 m`` is measured along C's x from C's origin. The paper
  prints its lateral axis with the opposite sign; quadcatch uses y to the left.

Time
----
One clock: seconds since the episode started (simulation time; on hardware, the camera's
hardware timestamps mapped to the control clock). Every ``t`` in a CSV or JSON is absolute on that
clock; only fitted polynomial coefficients are relative, to the ``t0`` reported beside them. A
measurement carries its capture time and becomes usable at capture time + delivery latency +
processing time; nothing may act on it earlier.

Command line
------------
Every command has ``--help``; with ``--json`` stdout carries exactly one JSON object (or JSON
lines where a command says so). Exit status: :data:`EXIT_OK` (a missed catch is a result),
:data:`EXIT_BAD_INPUT` with a message naming what is wrong and how to fix it, :data:`EXIT_INTERNAL`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

# --- physics ---------------------------------------------------------------------------------
GRAVITY_M_S2: Final[float] = 9.81  # paper Sec. III-C, along −z of C
AIR_DENSITY_KG_M3: Final[float] = 1.2
AIR_VISCOSITY_PA_S: Final[float] = 1.8e-5

# --- clocks ----------------------------------------------------------------------------------
CONTROL_DT_S: Final[float] = 0.001  # 1 kHz control, paper Sec. III-A/III-D
SIM_DT_S: Final[float] = 0.001  # physics step; CONTROL_DT_S / SIM_DT_S must be an integer
# Physics step of a catch episode: the robot–object contact (sim/contact.py) lasts 3–18 ms; at
# every corner of the sourced ranges (restitution down to 0.07, an overdamped contact) its
# impacts agree with the spring–damper within 20 % and ±0.03 in restitution from 0.2 ms on
# (0.25 ms resolves only e ≥ 0.15; benchmarks/bench_contact.py); control stays at 1 kHz
# (5 physics steps per tick).
CATCH_SIM_DT_S: Final[float] = 0.0002
# MuJoCo's no-slip post-solver in catch episodes: without it a soft friction constraint creeps
# under a steady load (a box pinched 1 cm off its centre turned 6.4° in a 2 g shake although its
# torsional friction held it; with 3 iterations 0.002°, benchmarks/bench_contact.py --noslip N).
# MuJoCo's other remedy (its docs, the impratio option): friction rows stiffer than the normal
# ones, impratio 1000 without the pass — 0.065° on the same bench, 0.6x the physics' cost — lost
# held-out throws (D centre, 200 paired throws: -3.5 points [-6.4, -0.6], McNemar p = 0.039,
# 4 more dropped, 4 more knocked away; docs/architecture.md, "The compiled per-tick path"), so
# the pass stays; impratio stays the model's 10.
CATCH_NOSLIP_ITERATIONS: Final[int] = 3
# ... as MuJoCo's post-processing PGS sweeps (False), not inside the Newton solver (its
# primalnoslip flag, MuJoCo 4.2: 0.66-0.77x the step's cost for 1-3 passes, bench_mj_step.py),
# which holds the 1 cm off-centre pinch's torsional creep far worse — 2.6 / 1.4 / 0.80 degrees
# for 1 / 2 / 3 passes against 0.002 (bench_contact.py --primal --noslip N), as MuJoCo's docs say
# of small torsional and rolling friction coefficients.
CATCH_NOSLIP_PRIMAL: Final[bool] = False
CATCH_IMPRATIO: Final[float] = 10.0
# MuJoCo integrator of catch episodes: semi-implicit Euler, which MuJoCo integrates with the
# joint damping implicit (eulerdamp); implicitfast adds the analytic derivatives of the velocity-
# dependent forces, and with air on every body of the model (the fluid model is global) those of
# the 14 bodies' drag cost 40 % of a physics step, for forces that stay explicit-stable at 0.2 ms
# (the robot's motors are torque sources; the box's drag is 4-12 % of its weight).
CATCH_INTEGRATOR: Final[str] = "euler"
CAMERA_FPS: Final[float] = 30.0  # D455 RGB + depth, paper Sec. III-B
STANDUP_GRID_DT_S: Final[float] = 0.010  # stand-up trajectory grid, paper Sec. III-A

# --- exit codes ------------------------------------------------------------------------------
EXIT_OK: Final[int] = 0
EXIT_INTERNAL: Final[int] = 1
EXIT_BAD_INPUT: Final[int] = 2

# --- catching (paper Sec. III-D) -------------------------------------------------------------
X_OFFSET_M: Final[float] = 0.25  # plane-intersection catch plane, along C's x
Y_OPENED_M: Final[float] = 0.15
Y_CLOSED_M: Final[float] = 0.01
T_THRESH_PAPER_S: Final[float] = 0.15  # the paper's closing threshold (found on its real robot)
KP_CARTESIAN_N_M: Final[float] = 400.0
KD_CARTESIAN_N_S_M: Final[float] = 8.0
KD_JOINT_N_M_S_RAD: Final[float] = 1.0
GMM_COMPONENTS_MAX: Final[int] = 6

# --- name sets: each defined here once, read by the library, the CLI and the campaigns ---------
#: the paper's three catch-point methods (Sec. III-D1), in its order; a user method is named by
#: its import path (``pkg.module:Class``) wherever these are accepted
CATCH_METHODS: Final[tuple[str, ...]] = ("plane", "min-distance", "gmm")
#: ``oracle``: the sensor model applied to the simulator's truth (no rendering); ``yolo``: the
#: detector on rendered (or real) frames
PERCEPTION_MODES: Final[tuple[str, ...]] = ("oracle", "yolo")
#: how an episode starts: kneeling (the keyframe) or standing up from four legs first
EPISODE_STARTS: Final[tuple[str, ...]] = ("kneel", "standup")
THROW_START_SPEED_M_S: Final[float] = 1.5  # see estimation.throw_start for the justification
RIDGE_LAMBDA: Final[float] = 1.0  # λ of the paper's gravity-informed normal equations

# --- the throw (CONTRACT "Throws") ---------------------------------------------------------------
RELEASE_DISTANCE_M: Final[float] = 2.0  # in front of C's origin, along x
RELEASE_HEIGHT_RANGE_M: Final[tuple[float, float]] = (1.0, 1.2)  # above the ground
FLIGHT_TIME_S: Final[float] = 0.45
FLIGHT_TIME_HALF_WIDTH_S: Final[float] = 0.05  # uniform ± around FLIGHT_TIME_S
#: the flight times accepted [s]: 2 m in 0.1 s is a 20 m/s throw, harder than a hand's; 3 s is
#: a lob, not a throw at the robot
FLIGHT_TIME_RANGE_S: Final[tuple[float, float]] = (0.1, 3.0)
AIM_SCATTER_SIGMA_M: Final[float] = 0.04  # per axis at the aim point
RELEASE_JITTER_T_SIGMA_S: Final[float] = 0.010
RELEASE_JITTER_POS_SIGMA_M: Final[float] = 0.02
HAND_PHASE_S: Final[float] = 0.3  # the hand carries the object along a short arc first
AIM_PRESETS: Final[tuple[str, ...]] = ("center", "low", "left", "right", "up")
LOW_AIM_BELOW_SHOULDER_M: Final[float] = 0.18  # the paper's "lower than 15 cm below the shoulders"
AIM_INSET_M: Final[float] = 0.02  # left/right/up presets sit 2 cm inside the closed-feet workspace
#: an explicit aim (or a min-distance centre) further than this from C's origin [m] is no throw
#: at the robot: its front feet reach ≈ 0.2 m
AIM_DISTANCE_MAX_M: Final[float] = 1.0


@dataclass(frozen=True)
class ThrowStyle:
    """How the box leaves the hand (CONTRACT "Throws": throw styles; every style an ASSUMPTION,
    the seed paper reports no orientation or spin).

    *Aligned* means the box's longest edge along C's ``long_axis`` (``"x"``: towards the robot),
    its largest face horizontal (a palm-up hold), so that the feet pinch across the second size.
    An orientation scatter r ~ N(0, σ² I₃) (r in C, σ = ``orientation_sigma_deg``) is applied as
    R = exp([r]×) · R_aligned. The angular velocity at release ω is in C; +ω_y is backspin (the
    box's top moving back towards the thrower at +x).

    Attributes:
        name: the style's name.
        random_orientation: a uniformly random orientation instead of the aligned one.
        orientation_sigma_deg: σ of the scatter about the aligned orientation [deg].
        long_axis: C's axis along which an aligned box's longest edge lies (``"x"`` or ``"y"``).
        spin_axis_random: ω = rate · u with u uniformly random and rate ~ N(0, σ²),
            σ = ``spin_sigma_rev_s[0]`` (isotropic σ required); otherwise ω_i ~ N(mean_i, σ_i²)
            per axis of C.
        backspin_rev_s: mean of ω_y [rev/s] (the means of ω_x and ω_z are 0).
        spin_sigma_rev_s: σ of ω along C's x, y, z [rev/s].
    """

    name: str
    random_orientation: bool
    orientation_sigma_deg: float
    long_axis: str
    spin_axis_random: bool
    backspin_rev_s: float
    spin_sigma_rev_s: tuple[float, float, float]


#: The CONTRACT's three throw styles; ``lab`` is the default.
THROW_STYLES: Final[dict[str, ThrowStyle]] = {
    # a careful underhand toss aimed at the robot
    "lab": ThrowStyle("lab", False, 10.0, "x", False, 0.5, (0.1, 0.25, 0.1)),
    # a less careful throw
    "casual": ThrowStyle("casual", False, 30.0, "x", False, 0.5, (0.5, 0.5, 0.5)),
    # a stress test: the project's default until 2026-12-23
    "tumbling": ThrowStyle("tumbling", True, 0.0, "x", True, 0.0, (2.0, 2.0, 2.0)),
}
DEFAULT_THROW_STYLE: Final[str] = "lab"


# --- the objects (CONTRACT "Objects") ------------------------------------------------------------
@dataclass(frozen=True)
class ObjectSpec:
    """A thrown box: full size along its own x, y, z [m], mass [kg], RGBA colour, role."""

    name: str
    size_m: tuple[float, float, float]
    mass_kg: float
    rgba: tuple[float, float, float, float]
    test_only: bool = False


OBJECTS: Final[dict[str, ObjectSpec]] = {
    "A": ObjectSpec("A", (0.15, 0.10, 0.07), 0.20, (0.85, 0.25, 0.20, 1.0)),
    "B": ObjectSpec("B", (0.12, 0.09, 0.06), 0.17, (0.20, 0.45, 0.85, 1.0)),
    "C": ObjectSpec("C", (0.14, 0.08, 0.08), 0.19, (0.95, 0.75, 0.15, 1.0)),
    "D": ObjectSpec("D", (0.10, 0.07, 0.05), 0.15, (0.30, 0.75, 0.35, 1.0), test_only=True),
}
TRAINING_OBJECTS: Final[tuple[str, ...]] = ("A", "B", "C")  # nothing is ever tuned on D
TEST_OBJECT: Final[str] = "D"

# --- the D455-like sensor (CONTRACT "The D455-like sensor") ---------------------------------------
STEREO_BASELINE_M: Final[float] = 0.095
STEREO_SUBPIXEL_PX: Final[float] = 0.08
DEPTH_MIN_RANGE_1280_M: Final[float] = 0.52  # at 1280×720; scales with the depth resolution
DEPTH_MAX_RANGE_M: Final[float] = 6.0  # beyond this a D455 reading is not trusted
DEPTH_QUANTUM_M: Final[float] = 0.001  # 1 mm depth units
DEPTH_HFOV_DEG: Final[float] = 87.0  # D455 depth field of view (horizontal)
COLOR_HFOV_DEG: Final[float] = 90.0  # D455 colour field of view (horizontal), approx.
#: capture → delivery latency of a frame (ASSUMPTION, docs/simulation-limits.md)
CAMERA_LATENCY_S: Final[float] = 0.080
#: the motors' command delay (ASSUMPTION, quadcatch.sim.actuator's docstring)
ACTUATOR_DELAY_S: Final[float] = 0.002
