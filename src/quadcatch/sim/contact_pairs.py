"""The robot–object contact realised in MuJoCo: every contact of the thrown box is an explicit
``<pair>`` (:func:`add_object_pairs`) whose solref (a spring–damper of the material's
stiffness and restitution, :func:`solref_for`), solreffriction (:func:`solreffriction_for`),
solimp and friction are set from a :class:`~quadcatch.sim.contact.ContactMaterial` per throw
(:class:`ObjectPairs`). The parameters and their sources: :mod:`quadcatch.sim.contact`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from quadcatch.config import require
from quadcatch.errors import ConfigError
from quadcatch.sim.contact import (
    CONDIM,
    DEFAULT_FRICTION_RESPONSE,
    FRICTION_RESPONSES,
    IMPEDANCE,
    IMPEDANCE_WIDTH_M,
    LEGACY_FRICTION,
    LEGACY_ROBOT_MARGIN_M,
    LEGACY_SOLIMP,
    LEGACY_SOLREF,
    MATERIALS,
    RUBBER_POISSON,
    RUBBER_SHEAR_MODULUS_PA,
    ContactMaterial,
    ContactRanges,
    ContactSample,
)


# --------------------------------------------------------------------------------------------
# MuJoCo parameters
# --------------------------------------------------------------------------------------------
def solref_for(material: ContactMaterial, mass_kg: float, timestep_s: float) -> tuple[float, float]:
    """MuJoCo's ``solref = (τ, ζ)`` realising ``material`` for a box of ``mass_kg``.

    ω = √(K / m), ζ from the restitution, τ = 1/(ζ ω) (see the module docstring).

    Raises:
        ConfigError: τ < 2 × ``timestep_s`` — MuJoCo would silently clamp it (``refsafe``);
            the message names the physics step that resolves this contact.
    """
    require(mass_kg > 0 and math.isfinite(mass_kg), f"mass_kg must be > 0, got {mass_kg!r}")
    require(timestep_s > 0, f"timestep_s must be > 0, got {timestep_s!r}")
    omega = math.sqrt(material.stiffness_n_m / mass_kg)
    zeta = material.damping_ratio
    tau = 1.0 / (zeta * omega)
    if tau < 2.0 * timestep_s * (1.0 - 1e-9):
        raise ConfigError(
            f"the contact K = {material.stiffness_n_m:.4g} N/m, e = {material.restitution:.3g} on "
            f"a {mass_kg} kg box needs solref time constant {tau * 1e3:.3f} ms, below 2 × the "
            f"{timestep_s * 1e3:g} ms physics step (MuJoCo would silently clamp it); use a "
            f"physics step ≤ {tau / 2 * 1e3:.3f} ms or a softer / livelier contact"
        )
    return tau, zeta


def check_resolvable(
    ranges: ContactRanges, masses_kg: tuple[float, ...], timestep_s: float
) -> None:
    """Refuse ranges that some corner would make MuJoCo clamp at ``timestep_s`` (every object)."""
    for m in masses_kg:
        for k in ("lo", "hi"):
            for e in ("lo", "hi"):
                solref_for(ranges.corner(k, e, "lo", "lo").foot, m, timestep_s)


def tangential_stiffness_n_m(material: ContactMaterial) -> float:
    """Mindlin's tangential stiffness of the contact patch, k_t = 8 G* a (Johnson 1985, §7.2),
    with 1/G* = (2 − ν)/G of the rubber (the paperboard's in-plane shear modulus, ≈ 1 GPa, is
    three orders stiffer and drops out) and ``patch_radius_m`` a [N/m]: 3.5 × 10⁴ N/m at
    a = 3 mm to 9.2 × 10⁴ N/m at 8 mm."""
    g_star = RUBBER_SHEAR_MODULUS_PA / (2.0 - RUBBER_POISSON)
    return 8.0 * g_star * material.patch_radius_m


def friction_time_s(material: ContactMaterial, mass_kg: float) -> float:
    """The friction rows' time constant [s]: √(m / k_t), the period scale of the box on the
    patch's tangential stiffness (:func:`tangential_stiffness_n_m`) — 1.3–2.4 ms for the
    objects: a contact sliding faster than ≈ μ N d τ / (2 m) (0.1–0.4 m/s at N = 100 N) carries
    Coulomb's μN, slower slip dies out within ≈ τ / 2 (sticking, on the scale of a tick).
    MuJoCo's friction rows of an elliptic cone have no position, only this first-order velocity
    decay (its modelling chapter, "Friction"): with the normal's τ (up to 32 ms for a lively,
    soft contact) a box sliding at 4 m/s between two feet pressed with 100 N each felt 20–40 N
    of friction instead of μ·200 N."""
    require(mass_kg > 0 and math.isfinite(mass_kg), f"mass_kg must be > 0, got {mass_kg!r}")
    return math.sqrt(mass_kg / tangential_stiffness_n_m(material))


def solreffriction_for(
    material: ContactMaterial,
    mass_kg: float,
    timestep_s: float,
    response: str,
    time_scale: float = 1.0,
) -> tuple[float, float]:
    """MuJoCo's ``solreffriction`` for ``response`` (:data:`FRICTION_RESPONSES`): ``(0, 0)``
    (use solref) for ``"normal"``, ``(time_scale · friction_time_s, 1)`` for ``"mindlin"`` (the
    damping ratio is ignored in friction rows; ``time_scale`` ≠ 1 only for sensitivity studies).

    Raises:
        ConfigError: an unknown response, or a time constant below 2 physics steps.
    """
    require(
        response in FRICTION_RESPONSES,
        f"unknown friction response {response!r}; choose one of {', '.join(FRICTION_RESPONSES)}",
    )
    require(
        math.isfinite(time_scale) and time_scale > 0,
        f"the friction time scale must be > 0, got {time_scale!r}",
    )
    if response == "normal":
        return 0.0, 0.0
    tau = time_scale * friction_time_s(material, mass_kg)
    if tau < 2.0 * timestep_s * (1.0 - 1e-9):
        raise ConfigError(
            f"the friction time constant {tau * 1e3:.3f} ms of a {mass_kg} kg box is below 2 × "
            f"the {timestep_s * 1e3:g} ms physics step; use a step ≤ {tau / 2 * 1e3:.3f} ms"
        )
    return tau, 1.0


def pair_friction(material: ContactMaterial) -> list[float]:
    mu = material.friction
    return [mu, mu, material.torsional_m, 0.0, 0.0]


def pair_solimp() -> list[float]:
    return [IMPEDANCE, IMPEDANCE, IMPEDANCE_WIDTH_M, 0.5, 2.0]


@dataclass
class ObjectPairs:
    """The compiled model's robot–object pairs, by material, to set per throw.

    Build with :meth:`from_model` after compiling a spec to which :func:`add_object_pairs`
    added the pairs.
    """

    ids: dict[str, np.ndarray] = field(default_factory=dict)
    robot_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @classmethod
    def from_model(cls, model: mujoco.MjModel, object_geom: str, floor_geom: str,
                   foot_geoms: tuple[str, ...]) -> ObjectPairs:  # fmt: skip
        obj = int(model.geom(object_geom).id)
        floor = int(model.geom(floor_geom).id)
        feet = {int(model.geom(g).id) for g in foot_geoms}
        groups: dict[str, list[int]] = {m: [] for m in MATERIALS}
        for i in range(model.npair):
            g1, g2 = int(model.pair_geom1[i]), int(model.pair_geom2[i])
            if obj not in (g1, g2):
                continue
            other = g2 if g1 == obj else g1
            groups["floor" if other == floor else "foot" if other in feet else "link"].append(i)
        ids = {m: np.array(v, dtype=int) for m, v in groups.items()}
        if any(v.size == 0 for v in ids.values()):
            raise ConfigError(
                f"the model lacks object pairs for {[m for m, v in ids.items() if v.size == 0]}; "
                "build the object with quadcatch.sim.objects.add_object"
            )
        robot = np.concatenate([ids["foot"], ids["link"]])
        return cls(ids, robot)

    def apply(
        self,
        model: mujoco.MjModel,
        sample: ContactSample,
        mass_kg: float,
        friction_response: str = DEFAULT_FRICTION_RESPONSE,
        friction_time_scale: float = 1.0,
    ) -> None:
        """Set every pair's solref, solreffriction (:func:`solreffriction_for`), solimp,
        friction, condim, margin from ``sample``."""
        dt = float(model.opt.timestep)
        for name in MATERIALS:
            mat: ContactMaterial = getattr(sample, name)
            idx = self.ids[name]
            model.pair_solref[idx] = solref_for(mat, mass_kg, dt)
            model.pair_solreffriction[idx] = solreffriction_for(
                mat, mass_kg, dt, friction_response, friction_time_scale
            )
            model.pair_solimp[idx] = pair_solimp()
            model.pair_friction[idx] = pair_friction(mat)
            model.pair_dim[idx] = CONDIM
            model.pair_margin[idx] = 0.0
            model.pair_gap[idx] = 0.0

    def apply_legacy(self, model: mujoco.MjModel) -> None:
        """The project's previous, non-physical object contact (comparisons only)."""
        every = np.concatenate([self.ids[m] for m in MATERIALS])
        model.pair_solref[every] = LEGACY_SOLREF
        model.pair_solreffriction[every] = 0.0
        model.pair_solimp[every] = LEGACY_SOLIMP
        s, t, r = LEGACY_FRICTION
        model.pair_friction[every] = (s, s, t, r, r)
        model.pair_dim[every] = CONDIM
        model.pair_margin[every] = 0.0
        model.pair_margin[self.robot_ids] = LEGACY_ROBOT_MARGIN_M
        model.pair_gap[every] = 0.0


def add_object_pairs(
    spec: mujoco.MjSpec,
    object_geom: str,
    floor_geom: str,
    foot_geoms: tuple[str, ...],
    sample: ContactSample,
    mass_kg: float,
) -> int:
    """Add one explicit pair between ``object_geom`` and every colliding robot geom and the floor,
    with ``sample``'s parameters; the object's own contype/conaffinity must be 0 (no other
    contact). Returns the number of pairs added."""
    dt = float(spec.option.timestep)
    n = 0
    for g in spec.geoms:
        name = g.name
        if not name or name == object_geom or (g.contype == 0 and g.conaffinity == 0):
            continue
        mat = (
            sample.floor
            if name == floor_geom
            else sample.foot
            if name in foot_geoms
            else sample.link
        )
        spec.add_pair(
            name=f"{object_geom}__{name}",
            geomname1=object_geom,
            geomname2=name,
            condim=CONDIM,
            friction=pair_friction(mat),
            solref=list(solref_for(mat, mass_kg, dt)),
            solimp=pair_solimp(),
            margin=0.0,
            gap=0.0,
        )
        n += 1
    return n
