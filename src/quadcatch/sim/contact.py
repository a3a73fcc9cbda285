"""The robot–object contact: physical parameters with sources and the per-throw ensemble (their
MuJoCo realisation: :mod:`quadcatch.sim.contact_pairs`).

Every contact between the thrown box and the robot (feet, calves, thighs, hips, trunk) or the floor
is an explicit MuJoCo ``<pair>`` (:func:`~quadcatch.sim.contact_pairs.add_object_pairs`); the box
takes part in no other (contype/conaffinity) contact, so nothing about it is left to MuJoCo's
geom-mixing rules. Three materials, each from physical reasoning (:class:`ContactRanges`,
``docs/world.md``):

``foot``   the Go1's rubber foot on the box's paperboard wall,
``link``   the aluminium / hard-plastic shell of a calf, thigh, hip or the trunk on the wall,
``floor``  the box on the floor (ends an episode; kept physical all the same).

Physical model and sources
--------------------------
Each contact is a linear spring–damper in the normal direction (stiffness ``K`` [N/m],
restitution ``e``) with Coulomb friction ``μ`` and a torsional friction torque.

* **Stiffness** ``K`` — the foot's rubber and the box's wall in series. Rubber of Shore A 60–80
  has E = 3.6–9.4 MPa by Gent's relation (A. N. Gent, *Rubber Chem. Technol.* 31, 896, 1958);
  a Hertz sphere of radius R = 23 mm (the foot) pressed on a flat with E* = E/(1−ν²), ν = 0.5,
  has the tangent stiffness k = (6 E*² R F)^(1/3) (K. L. Johnson, *Contact Mechanics*, 1985,
  §4.2): 2.5 × 10⁴ N/m at 5 N to 1.0 × 10⁵ N/m at 50 N. The wall is the softer part: a 0.5 mm
  folding-boxboard panel (E ≈ 4 GPa, B. Niskanen (ed.), *Paper Physics*, 2008) spanning 5–7 cm
  bends under a central load with k = D / (α a²), D = E t³ / 12(1−ν²), α = 0.0116 (simply
  supported square plate, S. Timoshenko & S. Woinowsky-Krieger, *Theory of Plates and Shells*,
  1959, §34) — only 0.7–1.5 × 10³ N/m when nothing backs it. The objects are filled boxes
  (150–200 g in 0.35–1.05 l: 190–430 kg/m³, against ≈ 30 g for the empty carton), so a dented
  panel meets its contents within millimetres; at the forces of a catch (tens of N squeezing,
  hundreds of N at a 4–5 m/s impact) the secant stiffness of panel-then-contents in series with
  the rubber is 5 × 10³ – 5 × 10⁴ N/m. A linear spring cannot follow Hertz's F^(1/3) hardening;
  the range is wide enough to hold the secant stiffness over 10–400 N. Drawn log-uniformly.
* **Restitution** ``e`` — 0.02–0.6 (uniform), from the one identification of cardboard boxes'
  impacts found: Jongeneel, Poort, van de Wouw & Saccon, "Experimental Validation of Nonsmooth
  Dynamics Simulations for Robotic Tossing Involving Friction and Impacts", IEEE T-RO 2023
  (Table "resulting parameters", reproduced in the public repository MaartenJongeneel/
  Paper-Tossing, ``figures/GITimg/TableResParams.jpg``; also ``performance/Validation.m``). Four
  carton boxes (0.30–1.43 kg) tossed onto a conveyor, e_N of Newton's impact law fitted in two
  ways: to each impact's post-impact velocity, e_N = 0.30–0.60; to whole tosses (impacts, slides,
  rest), e_N = 0.00–0.45, with a cost the authors call insensitive to e_N. The range spans both
  fits down to the smallest restitution the 0.2 ms physics step resolves within the contact
  bench's tolerances at the stiff end (0.07; MuJoCo's two-step clamp alone would allow 0.012,
  :func:`smallest_restitution`; ``benchmarks/bench_contact.py --scan-restitution``).
  Newton's e_N is the ratio of separating to approaching normal speed of a contact point in a
  rigid impact law; a face-on impact of the spring–damper has exactly that ratio, so e is taken
  as e_N (a rubber foot alone would rebound livelier, e ≈ 0.6–0.85 from its 40–70 % rebound
  resilience — the box's wall, the lossy side, bounds the pair).
* **Sliding friction** ``μ`` — rubber on paperboard (the foot) 0.5–0.9: "rubber on cardboard
  0.5–0.8" (The Engineering ToolBox, "Friction and Friction Coefficients for some Common
  Materials", engineeringtoolbox.com/friction-coefficients-d_778.html), and rubber feed rollers
  on uncoated paper 0.65–0.90 (paper-handling design figure, epsonprinterrepair.com/blog4.html,
  not peer reviewed): the range spans both; no source supports μ ≥ 1 for the pair. Aluminium /
  hard plastic (link) and the floor on paperboard 0.25–0.65: the same T-RO identification's μ of
  carton boxes on a conveyor belt and plate, 0.25–0.65 over its four boxes, both fits and both
  simulators.
* **Torsional friction** — the frictional torque that stops a contact spinning about its
  normal, for a Hertzian patch of radius a: M = (3π/16) μ a N (Johnson 1985, §7.3). MuJoCo's
  torsional coefficient is that length, (3π/16) μ a, with a = 3–8 mm (Hertz at 10–50 N gives
  3–4 mm on a rigid wall; a dented wall wraps the foot) — 0.9–4.7 mm, an order of magnitude below
  the 20 mm the project used before this model. Rolling friction is not modelled (condim 4).

Realisation in MuJoCo (what is set, in both regimes)
----------------------------------------------------
MuJoCo's soft contact is acceleration-level: with ``solref = (τ, ζ)`` and impedance ``d``
(``solimp``), the penetration r obeys r̈ = −ω² r − 2 ζ ω ṙ + (1 − d) a₀ with ω = 1/(τ ζ), a₀
the acceleration the contact would have without the constraint. quadcatch sets

* ``solimp = (d, d, 1 mm, 0.5, 2)`` with d = :data:`IMPEDANCE` = 0.95 (MuJoCo's default dmax,
  dmin raised to it so the spring is linear from first touch);
* ``solref = (τ, ζ)`` with ω = √(K / m) for the box's mass m, ζ the damping ratio whose
  *unilateral* Kelvin–Voigt impact (the force never pulls) has restitution e
  (:func:`damping_ratio_for_restitution`), and τ = 1/(ζ ω).

**Impact regime** (the contact's own dynamics dominate, a₀ ≪ ω² r): a box of effective mass m
against a much heavier body feels exactly the spring–damper K, e. Where the other body is light
the acceleration-level model keeps ω, so the realised stiffness is K · m_eff / m (the Go1's
front foot has a lateral effective mass of 0.42 kg in the kneel, so a free foot closing on the
box meets 0.68–0.74 K: ``benchmarks/bench_contact.py``).
**Static regime** (a steady force F, e.g. the squeeze): MuJoCo balances F with
r = (1 − d) F / K, i.e. a static stiffness K / (1 − d) = 20 K — the held box's penetration is a
twentieth of the physical F / K (both below a millimetre at the squeeze force with the stiff
end, 0.4 mm against 8 mm with the soft one). ``benchmarks/bench_contact.py`` measures both.

MuJoCo silently raises a time constant below two physics steps to 2 × timestep (``refsafe``);
:func:`~quadcatch.sim.contact_pairs.solref_for` refuses such a parameter set instead, naming
the step that would resolve it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Final

import numpy as np
from scipy.optimize import brentq

from quadcatch.config import require
from quadcatch.errors import ConfigError

#: Impedance of every robot–object contact (solimp dmin = dmax): MuJoCo's default dmax.
IMPEDANCE: Final[float] = 0.95
#: solimp width [m] (irrelevant with dmin = dmax; MuJoCo's default).
IMPEDANCE_WIDTH_M: Final[float] = 0.001
#: condim of every robot–object contact: normal, two sliding directions, torsion.
CONDIM: Final[int] = 4
#: Torsional friction of a Hertzian patch: M = TORSION_FACTOR · μ · a · N (Johnson 1985 §7.3).
TORSION_FACTOR: Final[float] = 3.0 * math.pi / 16.0

MATERIALS: Final[tuple[str, ...]] = ("foot", "link", "floor")
#: How the friction dimensions of a contact respond (``EpisodeConfig.friction_response``):
#: ``"normal"`` — MuJoCo's default, the friction rows relax with the *normal* solref's time
#: constant τ = 1/(ζω) (what every episode did before 2026-12-23: a lively contact, small ζ, then
#: has a sluggish friction that cannot reach μN while sliding); ``"mindlin"`` — their own time
#: constant from the contact's tangential stiffness
#: (:func:`~quadcatch.sim.contact_pairs.friction_time_s`), so that a sliding contact carries
#: Coulomb's μN whatever its restitution.
FRICTION_RESPONSES: Final[tuple[str, ...]] = ("normal", "mindlin")
#: The friction rows of every episode and bench rig unless told otherwise (since 2026-12-24;
#: ``"normal"``, MuJoCo's own, before): their own Mindlin time constant (docs/world.md).
DEFAULT_FRICTION_RESPONSE: Final[str] = "mindlin"
#: Shear modulus of the foot's rubber [Pa]: G = E / (2 (1 + ν)) = E / 3 (ν = 0.5) at the middle
#: of Gent's E = 3.6–9.4 MPa for Shore A 60–80 (the stiffness source above).
RUBBER_SHEAR_MODULUS_PA: Final[float] = 0.5 * (3.6e6 + 9.4e6) / 3.0
#: Poisson's ratio of rubber (incompressible).
RUBBER_POISSON: Final[float] = 0.5
#: Contact models an episode can run with (``EpisodeConfig.contact``).
CONTACT_MODELS: Final[tuple[str, ...]] = ("ensemble", "nominal", "legacy")

#: The contact the project used before this model (non-physical, kept for comparisons only):
#: every object contact took the object's solref (0.02, 1) — ≈ 375 N/m critically damped for
#: a 0.15 kg box — MuJoCo's default solimp, friction (0.8, 0.02 m torsional), condim 4, and the
#: robot geoms' 1 mm margin.
LEGACY_SOLREF: Final[tuple[float, float]] = (0.02, 1.0)
LEGACY_SOLIMP: Final[tuple[float, float, float, float, float]] = (0.9, 0.95, 0.001, 0.5, 2.0)
LEGACY_FRICTION: Final[tuple[float, float, float]] = (0.8, 0.02, 0.0001)
LEGACY_ROBOT_MARGIN_M: Final[float] = 0.001


@dataclass(frozen=True)
class ContactMaterial:
    """One robot–object contact, in physical units.

    Attributes:
        stiffness_n_m: normal stiffness K [N/m].
        restitution: coefficient of restitution e of a normal impact, in (0, 1).
        friction: sliding friction coefficient μ.
        patch_radius_m: radius a of the contact patch [m] (sets the torsional friction).
    """

    stiffness_n_m: float
    restitution: float
    friction: float
    patch_radius_m: float

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            require(
                isinstance(v, (int, float)) and math.isfinite(v) and v > 0,
                f"ContactMaterial.{f.name} must be a finite number > 0, got {v!r}",
            )
        require(
            self.restitution < RESTITUTION_MAX,
            f"ContactMaterial.restitution must be < {RESTITUTION_MAX} (an impact that loses "
            f"nothing cannot be a box on rubber), got {self.restitution}",
        )
        require(
            self.restitution > RESTITUTION_MIN,
            f"ContactMaterial.restitution must be > {RESTITUTION_MIN:.2g} (the spring–damper "
            f"overdamped at ζ = {ZETA_MAX:g}; a physics step resolves far less, see "
            f"smallest_restitution), got {self.restitution}",
        )

    @property
    def torsional_m(self) -> float:
        """MuJoCo's torsional friction coefficient (3π/16) μ a [m]."""
        return TORSION_FACTOR * self.friction * self.patch_radius_m

    @property
    def damping_ratio(self) -> float:
        """ζ of the unilateral spring–damper with restitution :attr:`restitution`."""
        return damping_ratio_for_restitution(self.restitution)


@dataclass(frozen=True)
class ContactSample:
    """The three materials of one throw (or of the nominal world)."""

    foot: ContactMaterial
    link: ContactMaterial
    floor: ContactMaterial

    def to_dict(self) -> dict[str, dict[str, float]]:
        return {m: asdict(getattr(self, m)) for m in MATERIALS}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ContactSample:
        try:
            return cls(**{m: ContactMaterial(**data[m]) for m in MATERIALS})
        except (KeyError, TypeError) as exc:
            raise ConfigError(
                f"a contact sample needs {', '.join(MATERIALS)}, each with "
                f"{', '.join(f.name for f in fields(ContactMaterial))}: {exc}"
            ) from None


Range = tuple[float, float]


def _check_range(name: str, r: Range, low: float, high: float) -> None:
    require(
        len(r) == 2 and all(math.isfinite(float(v)) for v in r) and low < r[0] <= r[1] < high,
        f"ContactRanges.{name} must be (lo, hi) with {low} < lo ≤ hi < {high}, got {r!r}",
    )


@dataclass(frozen=True)
class ContactRanges:
    """The stated range of every contact parameter (sources in the module docstring).

    One stiffness and one restitution are drawn per throw and shared by the three materials (the
    box's wall is the compliant, lossy side of every one of its contacts); friction is drawn per
    material, the patch radius once.

    Attributes:
        stiffness_n_m: K [N/m], drawn log-uniformly.
        restitution: e, uniform.
        foot_friction: μ rubber on paperboard, uniform.
        link_friction: μ aluminium / hard plastic on paperboard, uniform.
        floor_friction: μ paperboard on the floor, uniform.
        patch_radius_m: a [m], uniform.
    """

    stiffness_n_m: Range = (5.0e3, 5.0e4)
    restitution: Range = (0.07, 0.6)
    foot_friction: Range = (0.5, 0.9)
    link_friction: Range = (0.25, 0.65)
    floor_friction: Range = (0.25, 0.65)
    patch_radius_m: Range = (0.003, 0.008)

    def __post_init__(self) -> None:
        _check_range("stiffness_n_m", self.stiffness_n_m, 0.0, math.inf)
        _check_range("restitution", self.restitution, RESTITUTION_MIN, RESTITUTION_MAX)
        for name in ("foot_friction", "link_friction", "floor_friction"):
            _check_range(name, getattr(self, name), 0.0, 10.0)
        _check_range("patch_radius_m", self.patch_radius_m, 0.0, 0.05)

    def _sample(
        self, k: float, e: float, mu: tuple[float, float, float], a: float
    ) -> ContactSample:
        return ContactSample(*(ContactMaterial(k, e, m, a) for m in mu))

    def nominal(self) -> ContactSample:
        """The middle of every range (geometric mean of the stiffness)."""
        mid = lambda r: 0.5 * (r[0] + r[1])  # noqa: E731
        k = math.sqrt(self.stiffness_n_m[0] * self.stiffness_n_m[1])
        mu = (mid(self.foot_friction), mid(self.link_friction), mid(self.floor_friction))
        return self._sample(k, mid(self.restitution), mu, mid(self.patch_radius_m))

    def draw(self, rng: np.random.Generator) -> ContactSample:
        """One throw's materials, from ``rng`` (six draws, always in the same order)."""
        lo, hi = np.log(self.stiffness_n_m)
        k = float(np.exp(rng.uniform(lo, hi)))
        e = float(rng.uniform(*self.restitution))
        mu = tuple(
            float(rng.uniform(*r))
            for r in (self.foot_friction, self.link_friction, self.floor_friction)
        )
        a = float(rng.uniform(*self.patch_radius_m))
        return self._sample(k, e, mu, a)  # type: ignore[arg-type]

    def corner(self, stiffness: str, restitution: str, friction: str, patch: str) -> ContactSample:
        """A corner of the ranges: each argument ``"lo"`` or ``"hi"`` (the contact bench)."""
        pick = {"lo": 0, "hi": 1}
        for name, v in (("stiffness", stiffness), ("restitution", restitution),
                        ("friction", friction), ("patch", patch)):  # fmt: skip
            require(v in pick, f"corner {name} must be 'lo' or 'hi', got {v!r}")
        mu = tuple(
            r[pick[friction]] for r in (self.foot_friction, self.link_friction, self.floor_friction)
        )
        return self._sample(
            self.stiffness_n_m[pick[stiffness]],
            self.restitution[pick[restitution]],
            mu,  # type: ignore[arg-type]
            self.patch_radius_m[pick[patch]],
        )


# --------------------------------------------------------------------------------------------
# The unilateral Kelvin–Voigt impact (closed form, unit mass and ω = 1)
# --------------------------------------------------------------------------------------------
def _impact_unit(zeta: float) -> tuple[float, float, float, float]:
    """(restitution, contact time, max penetration, peak force) of a unilateral Kelvin–Voigt
    impact with ω = 1, unit mass and unit impact speed, for any damping ratio ζ > 0.

    x'' = −x − 2ζx' while the force x + 2ζx' is positive; x(0) = 0, x'(0) = 1. The contact ends
    when the force reaches zero (the spring–damper would pull); the body leaves at −x'(t*).

    * ζ < 1 (underdamped): x = e^(−ζt) sin(ω_d t)/ω_d, ω_d = √(1 − ζ²);
    * ζ = 1 (critical): x = t e^(−t), the force (2 − t) e^(−t) ends the contact at t* = 2,
      e = e^(−2) ≈ 0.135;
    * ζ > 1 (overdamped): x = (e^(s₁t) − e^(s₂t))/(s₁ − s₂), s₁,₂ = −ζ ± √(ζ² − 1); the force
      [(1 + 2ζs₁) e^(s₁t) − (1 + 2ζs₂) e^(s₂t)]/(s₁ − s₂) reaches zero at
      t* = ln[(1 + 2ζs₂)/(1 + 2ζs₁)]/(s₁ − s₂) (both factors are negative for every ζ > 1), so a
      unilateral contact keeps a little rebound however large ζ: e ≈ 0.076 at ζ = 1.5, 0.048 at 2,
      0.024 at 3 (→ 0 as ζ → ∞).
    """
    if abs(zeta - 1.0) < 1e-7:
        e, t_end, x_max = math.exp(-2.0), 2.0, math.exp(-1.0)
        ts = np.linspace(0.0, t_end, 2001)
        force = (2.0 - ts) * np.exp(-ts)
    elif zeta < 1.0:
        wd = math.sqrt(1.0 - zeta * zeta)
        t_end = (math.pi - math.atan2(2.0 * zeta * wd, 1.0 - 2.0 * zeta * zeta)) / wd
        e = -math.exp(-zeta * t_end) * (math.cos(wd * t_end) - zeta / wd * math.sin(wd * t_end))
        t_max = math.atan2(wd, zeta) / wd
        x_max = math.exp(-zeta * t_max) * math.sin(wd * t_max) / wd
        ts = np.linspace(0.0, t_end, 2001)
        force = np.exp(-zeta * ts) * (
            (1.0 - 2.0 * zeta * zeta) / wd * np.sin(wd * ts) + 2.0 * zeta * np.cos(wd * ts)
        )
    else:
        root = math.sqrt(zeta * zeta - 1.0)
        s1, s2 = -zeta + root, -zeta - root
        c1, c2 = 1.0 + 2.0 * zeta * s1, 1.0 + 2.0 * zeta * s2
        t_end = math.log(c2 / c1) / (s1 - s2)
        e = -(s1 * math.exp(s1 * t_end) - s2 * math.exp(s2 * t_end)) / (s1 - s2)
        t_max = math.log(s2 / s1) / (s1 - s2)
        x_max = (math.exp(s1 * t_max) - math.exp(s2 * t_max)) / (s1 - s2)
        ts = np.linspace(0.0, t_end, 2001)
        force = (c1 * np.exp(s1 * ts) - c2 * np.exp(s2 * ts)) / (s1 - s2)
    return e, t_end, x_max, float(force.max())


#: The largest damping ratio the mapping solves for: e(ζ_max) is the smallest restitution a
#: :class:`ContactMaterial` may state. Whether a physics step can resolve it is a separate check
#: (:func:`~quadcatch.sim.contact_pairs.solref_for`: τ = 1/(ζω) must stay ≥ 2 steps).
ZETA_MAX: Final[float] = 50.0
#: Restitution is bounded on both sides for a spring–damper that never pulls.
RESTITUTION_MAX: Final[float] = 0.99
RESTITUTION_MIN: Final[float] = _impact_unit(ZETA_MAX)[0]
_ZETA_UNDERDAMPED: Final[float] = 0.999
_E_UNDERDAMPED: Final[float] = _impact_unit(_ZETA_UNDERDAMPED)[0]

#: The ranges every episode draws from (module docstring).
DEFAULT_RANGES: Final[ContactRanges] = ContactRanges()
#: The ranges before they were re-sourced (2026-12-23): restitution 0.2–0.6 (an assumption),
#: foot μ 0.5–1.0, link 0.3–0.6, floor 0.4–0.8 (handbook ranges without a pair-specific figure).
#: With ``throw_style = "tumbling"`` and a 0.25 ms physics step they reproduce the earlier
#: default world bit for bit (``scripts/old_world_check.py``).
UNSOURCED_RANGES: Final[ContactRanges] = ContactRanges(
    restitution=(0.2, 0.6),
    foot_friction=(0.5, 1.0),
    link_friction=(0.3, 0.6),
    floor_friction=(0.4, 0.8),
)


def contact_ranges(overrides: Mapping[str, Any]) -> ContactRanges:
    """:data:`DEFAULT_RANGES` with the given fields replaced (each a ``(lo, hi)`` pair).

    Raises:
        ConfigError: an unknown field or a malformed range (both named).
    """
    if not overrides:
        return DEFAULT_RANGES
    valid = [f.name for f in fields(ContactRanges)]
    unknown = sorted(set(overrides) - set(valid))
    require(
        not unknown,
        f"unknown contact range(s) {', '.join(unknown)}; valid: {', '.join(valid)}",
    )
    given: dict[str, Range] = {}
    for k, v in overrides.items():
        require(
            isinstance(v, (list, tuple))
            and len(v) == 2
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v),
            f"contact_ranges.{k} must be [lo, hi], got {v!r}",
        )
        given[k] = (float(v[0]), float(v[1]))
    return replace(DEFAULT_RANGES, **given)


def damping_ratio_for_restitution(e: float) -> float:
    """The damping ratio ζ whose unilateral spring–damper impact has restitution ``e``.

    A damper that may not pull ends the contact early (at zero force, not at zero penetration),
    so ζ is larger than the bilateral ``−ln e / √(π² + ln² e)``: e = 0.6 → ζ ≈ 0.15,
    e = 0.2 → ζ ≈ 0.74; below e = e^(−2) ≈ 0.135 (critical damping) the spring–damper is
    overdamped: e = 0.076 → ζ ≈ 1.5, e = 0.048 → ζ ≈ 2, e = 0.024 → ζ ≈ 3.

    Raises:
        ConfigError: ``e`` outside (RESTITUTION_MIN, RESTITUTION_MAX).
    """
    require(
        RESTITUTION_MIN < e < RESTITUTION_MAX,
        f"restitution must be in ({RESTITUTION_MIN:.2g}, {RESTITUTION_MAX}), got {e!r}",
    )
    # the underdamped bracket as before the overdamped extension, so that those ζ keep their bits
    lo, hi = (1e-4, _ZETA_UNDERDAMPED) if e >= _E_UNDERDAMPED else (_ZETA_UNDERDAMPED, ZETA_MAX)
    return float(brentq(lambda z: _impact_unit(z)[0] - e, lo, hi, xtol=1e-12))


def smallest_restitution(stiffness_n_m: float, mass_kg: float, timestep_s: float) -> float:
    """The smallest restitution a contact of stiffness K on a box of mass m can have at this
    physics step without MuJoCo's two-step clamp: τ = 1/(ζω) ≥ 2 Δt with ω = √(K/m) gives
    ζ ≤ 1/(2 Δt ω), and e(ζ) falls with ζ."""
    omega = math.sqrt(stiffness_n_m / mass_kg)
    zeta = min(1.0 / (2.0 * timestep_s * omega), ZETA_MAX)
    return _impact_unit(zeta)[0]


@dataclass(frozen=True)
class ImpactPrediction:
    """What the spring–damper (K, e) predicts for an impact of mass ``m_eff`` at ``speed``."""

    contact_time_s: float
    restitution: float
    max_penetration_m: float
    peak_force_n: float


def predict_impact(
    material: ContactMaterial, m_eff_kg: float, speed_m_s: float
) -> ImpactPrediction:
    """The unilateral spring–damper's impact (no gravity): scales of :func:`_impact_unit`."""
    omega = math.sqrt(material.stiffness_n_m / m_eff_kg)
    e, t_end, x_max, f_max = _impact_unit(material.damping_ratio)
    return ImpactPrediction(
        contact_time_s=t_end / omega,
        restitution=e,
        max_penetration_m=x_max * speed_m_s / omega,
        peak_force_n=f_max * m_eff_kg * omega * speed_m_s,
    )


def static_penetration_m(material: ContactMaterial, force_n: float) -> tuple[float, float]:
    """(MuJoCo's static penetration (1 − d) F / K, the physical F / K) under a steady force."""
    return (1.0 - IMPEDANCE) * force_n / material.stiffness_n_m, force_n / material.stiffness_n_m
