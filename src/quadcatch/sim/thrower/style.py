"""Throw styles: how the box leaves the hand (CONTRACT "Throws"), their overrides, the draw of
the release orientation and spin, and the statistics a style is checked by.

A style (:class:`~quadcatch.conventions.ThrowStyle`) is named (``lab``, ``casual``,
``tumbling``: :data:`~quadcatch.conventions.THROW_STYLES`); every field can be overridden
(:func:`resolve_throw_style`). The draw (:func:`draw_release_attitude`) is the last draw of a
throw's plan, so styles change nothing else about a throw drawn from the same seed:

* ``random_orientation``: the spin, then a uniformly random orientation (4 normals) — with
  ``spin_axis_random`` the project's draw before styles, in the same order, so ``tumbling``
  reproduces those throws bit for bit;
* aligned: the scatter r ~ N(0, σ_r² I₃) (3 normals), R = exp([r]×) · R_aligned, then the spin.

The spin: with ``spin_axis_random`` ω = 2π · rate · u, an axis u ~ uniform on the sphere
(3 normals) and a rate ~ N(0, σ²) (1 normal); without, ω_i = 2π σ_i n_i per axis of C
(3 normals); then the backspin (0, 2π backspin, 0) is added.

The statistics (:func:`attitude_statistics`): |ω| and the angle between the pinch line (C's y)
and the box's nearest face normal, arccos maxᵢ |R_{y i}| — 0° when a face looks straight at
each foot.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from quadcatch.config import require
from quadcatch.conventions import THROW_STYLES, ThrowStyle
from quadcatch.errors import ConfigError
from quadcatch.geometry import quat_to_matrix

#: the C axes an aligned box's longest edge may lie along
LONG_AXES: tuple[str, ...] = ("x", "y")
#: the style fields that an episode or throw configuration may override
OVERRIDES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(ThrowStyle))[1:]


def resolve_throw_style(name: str, **overrides: Any) -> ThrowStyle:
    """The named style with the given fields replaced (``None`` keeps the style's value).

    Args:
        name: ``lab``, ``casual`` or ``tumbling``.
        overrides: any of :data:`OVERRIDES`; ``spin_sigma_rev_s`` may be one number (the same σ
            along every axis) or three.

    Raises:
        ConfigError: an unknown style or field, or a value out of range (named).
    """
    if name not in THROW_STYLES:
        raise ConfigError(f"unknown throw style {name!r}; choose one of {', '.join(THROW_STYLES)}")
    unknown = sorted(set(overrides) - set(OVERRIDES))
    require(not unknown, f"unknown throw-style field(s) {unknown}; valid: {', '.join(OVERRIDES)}")
    given = {k: v for k, v in overrides.items() if v is not None}
    if "spin_sigma_rev_s" in given:
        given["spin_sigma_rev_s"] = _sigma3(given["spin_sigma_rev_s"])
    style = dataclasses.replace(THROW_STYLES[name], **given)
    check_throw_style(style)
    return style


def _sigma3(v: Any) -> tuple[float, float, float]:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return (float(v), float(v), float(v))
    if isinstance(v, Sequence) and not isinstance(v, str) and len(v) == 3:
        try:
            return (float(v[0]), float(v[1]), float(v[2]))
        except (TypeError, ValueError):
            pass
    raise ConfigError(
        f"spin_sigma_rev_s must be one number or three (σ along C's x, y, z in rev/s), got {v!r}"
    )


def check_throw_style(style: ThrowStyle) -> None:
    """Refuse a style whose values are out of range (the message names the field)."""
    for name in ("random_orientation", "spin_axis_random"):
        require(
            isinstance(getattr(style, name), bool),
            f"throw style {name} must be true or false, got {getattr(style, name)!r}",
        )
    require(
        isinstance(style.orientation_sigma_deg, (int, float))
        and 0.0 <= style.orientation_sigma_deg <= 180.0,
        "throw style orientation_sigma_deg must be in [0, 180] degrees, got "
        f"{style.orientation_sigma_deg!r}",
    )
    require(
        style.long_axis in LONG_AXES,
        f"throw style long_axis must be one of {', '.join(LONG_AXES)}, got {style.long_axis!r}",
    )
    require(
        isinstance(style.backspin_rev_s, (int, float))
        and math.isfinite(style.backspin_rev_s)
        and abs(style.backspin_rev_s) <= 20.0,
        f"throw style backspin_rev_s must be finite and within ±20 rev/s, got "
        f"{style.backspin_rev_s!r}",
    )
    sig = _sigma3(style.spin_sigma_rev_s)
    require(
        all(math.isfinite(s) and 0.0 <= s <= 20.0 for s in sig),
        f"throw style spin_sigma_rev_s must be in [0, 20] rev/s per axis, got {sig}",
    )
    if style.spin_axis_random:
        require(
            sig[0] == sig[1] == sig[2],
            "a spin about a uniformly random axis has one rate σ: spin_sigma_rev_s must be the "
            f"same along every axis, got {sig}",
        )


def aligned_rotation(size_m: Sequence[float], long_axis: str = "x") -> np.ndarray:
    """R_aligned (C ← box): the longest box edge along C's ``long_axis``, the shortest vertical
    (the largest face horizontal), the middle one along the remaining horizontal axis."""
    order = np.argsort(-np.asarray(size_m, dtype=float), kind="stable")  # longest first
    long_c, mid_c = (0, 1) if long_axis == "x" else (1, 0)
    R = np.zeros((3, 3))
    R[long_c, order[0]] = 1.0
    R[mid_c, order[1]] = 1.0
    R[2, order[2]] = 1.0
    if np.linalg.det(R) < 0:  # a box is symmetric: flip its vertical axis to stay a rotation
        R[2, order[2]] = -1.0
    return R


def _random_unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.standard_normal(3)
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else np.array([1.0, 0.0, 0.0])


def random_quat(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random orientation: a unit quaternion (w, x, y, z) with w ≥ 0."""
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    q = np.array([w, x, y, z])
    return q if q[0] >= 0 else -q


def _draw_spin(
    style: ThrowStyle, sig: tuple[float, float, float], rng: np.random.Generator
) -> np.ndarray:
    """ω in C [rad/s] before backspin: about a uniformly random axis at rate ~ N(0, σ²) (3 + 1
    normals) where ``style.spin_axis_random``, else ω_i = 2π σ_i n_i per axis of C (3 normals)."""
    if style.spin_axis_random:
        spin_axis = _random_unit(rng)
        return 2 * math.pi * sig[0] * float(rng.standard_normal()) * spin_axis
    return 2 * math.pi * (np.array(sig) * rng.standard_normal(3))


def draw_release_attitude(
    style: ThrowStyle, size_m: Sequence[float], rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The box's orientation (quaternion w, x, y, z; C ← box) and angular velocity in C [rad/s]
    at release, drawn from ``rng`` in the fixed order of the module docstring."""
    sig = _sigma3(style.spin_sigma_rev_s)
    if style.random_orientation:  # the spin first: the draw before styles, in its order
        spin = _draw_spin(style, sig, rng)
        quat = random_quat(rng)
    else:
        r = math.radians(style.orientation_sigma_deg) * rng.standard_normal(3)
        R = Rotation.from_rotvec(r).as_matrix() @ aligned_rotation(size_m, style.long_axis)
        quat = _quat_wxyz(R)
        spin = _draw_spin(style, sig, rng)
    if style.backspin_rev_s:
        spin = spin + np.array([0.0, 2 * math.pi * style.backspin_rev_s, 0.0])
    return quat, spin


def pinch_face_angles_deg(R_C_box: np.ndarray) -> np.ndarray:
    """The angle between the pinch line (C's y) and the box's nearest face normal [deg] of a
    box rotation (C ← box) ``(3, 3)``, or of each of a stack ``(..., 3, 3)``: C's y seen in the
    box's frame is the row ``R[1, :]``; its largest component is the cosine to the nearest face."""
    c = np.minimum(1.0, np.max(np.abs(np.asarray(R_C_box, dtype=float)[..., 1, :]), axis=-1))
    return np.degrees(np.arccos(c))


def pinch_face_angle_deg(quat_wxyz: np.ndarray) -> float:
    """The angle between the pinch line (C's y) and the box's nearest face normal [deg]."""
    return float(pinch_face_angles_deg(quat_to_matrix(np.asarray(quat_wxyz, dtype=float))))


def attitude_statistics(quats: np.ndarray, spins_rad_s: np.ndarray) -> dict[str, float]:
    """Mean and RMS of |ω| [rev/s] and of the pinch-line-to-face angle [deg] over draws."""
    w = np.linalg.norm(np.asarray(spins_rad_s, dtype=float), axis=1) / (2 * math.pi)
    a = pinch_face_angles_deg(quat_to_matrix(np.asarray(quats, dtype=float).reshape(-1, 4)))
    return {
        "spin_mean_rev_s": float(w.mean()),
        "spin_rms_rev_s": float(np.sqrt(np.mean(w**2))),
        "face_angle_mean_deg": float(a.mean()),
        "face_angle_rms_deg": float(np.sqrt(np.mean(a**2))),
    }


def style_to_dict(style: ThrowStyle) -> dict[str, Any]:
    """The style as plain JSON values (records, manifests, the campaign id)."""
    out = dataclasses.asdict(style)
    out["spin_sigma_rev_s"] = list(_sigma3(style.spin_sigma_rev_s))
    return out
