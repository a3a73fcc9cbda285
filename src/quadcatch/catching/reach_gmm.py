"""The mixture of catch positions behind the GMM method (seed paper Sec. III-D1).

The paper fits a Gaussian mixture (EM) to 100 human-directed catch demonstrations and chooses
the number of components by BIC (it found K = 1). :meth:`ReachGmm.fit` does the same with
scikit-learn's ``GaussianMixture`` (full covariances), K = 1..K_max, lowest BIC wins.

Files are versioned JSON, never pickle::

    {"format": "quadcatch.reach_gmm", "version": 1, "frame": "C", "units": "m",
     "weights": [...K], "means": [[x, y, z], ...], "covariances": [[[...3], ...3], ...K],
     "bic": [{"k": 1, "bic": ...}, ...], "selected_k": K, "n_points": N, "seed": S}

A file that is not JSON, has another format, version, frame or unit, wrong shapes, weights that
do not sum to 1 or covariances that are not symmetric positive definite raises
:class:`~quadcatch.errors.ArtifactError` naming the file and the problem.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from quadcatch.conventions import GMM_COMPONENTS_MAX
from quadcatch.errors import ArtifactError, ConfigError, DataError
from quadcatch.fileio import input_problem

FORMAT: Final[str] = "quadcatch.reach_gmm"
VERSION: Final[int] = 1
_LOG2PI: Final[float] = math.log(2.0 * math.pi)

#: The shipped reach mixture (fitted by ``quadcatch demos fit`` to the simulated demonstrations).
DEFAULT_GMM_PATH: Path = Path(__file__).with_name("assets") / "reach_gmm.json"


@dataclass(frozen=True)
class ReachGmm:
    """A Gaussian mixture over catch positions in C [m].

    Attributes:
        weights: (K,) mixing weights (sum 1).
        means: (K, 3) component means [m].
        covariances: (K, 3, 3) full covariances [m²].
        bic: the BIC table of the fit, ``[{"k": k, "bic": value}, ...]`` (empty if built by hand).
        meta: extra provenance (``n_points``, ``seed``...).
    """

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    bic: list[dict[str, float]] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    _prec_chol: np.ndarray = field(init=False, repr=False, compare=False)
    _log_norm: np.ndarray = field(init=False, repr=False, compare=False)
    _k: int = field(init=False, repr=False, compare=False)
    _Lt: np.ndarray = field(init=False, repr=False, compare=False)
    _muL: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        w = np.asarray(self.weights, dtype=float).reshape(-1)
        k = w.shape[0]
        m = np.asarray(self.means, dtype=float)
        c = np.asarray(self.covariances, dtype=float)
        problem = _check_arrays(w, m, c)
        if problem is not None:
            raise ConfigError(f"invalid ReachGmm: {problem}")
        chol = np.linalg.cholesky(c)
        # precision Cholesky factors (Σ⁻¹ = Lᵀ L with L = chol⁻¹) and log-normalisers
        prec_chol = np.linalg.inv(chol)
        log_norm = (
            np.log(w) - 0.5 * 3 * _LOG2PI - np.sum(np.log(np.diagonal(chol, 0, 1, 2)), axis=1)
        )
        for name, arr in (("weights", w), ("means", m), ("covariances", c)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "_prec_chol", prec_chol)
        object.__setattr__(self, "_log_norm", log_norm)
        object.__setattr__(self, "_k", k)
        # stacked whitening: y_k = L_k (x − μ_k) for all k in one (N, 3) @ (3, 3K) product
        Lt = np.concatenate([prec_chol[i].T for i in range(k)], axis=1)
        object.__setattr__(self, "_Lt", Lt)
        object.__setattr__(self, "_muL", np.concatenate([prec_chol[i] @ m[i] for i in range(k)]))

    @property
    def n_components(self) -> int:
        return int(self._k)

    @property
    def log_norm(self) -> np.ndarray:
        """Per component its log weight + Gaussian normaliser, (K,): ``logpdf`` of a point at
        Mahalanobis² q_k is ``logsumexp_k(log_norm_k − q_k / 2)``."""
        return self._log_norm

    # --- evaluation ----------------------------------------------------------------------------
    def logpdf(self, p: npt.ArrayLike) -> float | np.ndarray:
        """log density at (3,) → float, or (N, 3) → (N,) [log 1/m³]."""
        x = np.asarray(p, dtype=float)
        if x.shape[-1] != 3:
            raise ValueError(f"points must have shape (3,) or (N, 3), got {x.shape}")
        X = x.reshape(-1, 3)
        y = X @ self._Lt
        y -= self._muL
        y *= y
        comp = y.reshape(X.shape[0], self._k, 3).sum(axis=2)  # (N, K) Mahalanobis²
        comp *= -0.5
        comp += self._log_norm
        if self._k == 1:
            out = comp[:, 0]
        else:
            mx = comp.max(axis=1)
            comp -= mx[:, None]
            out = mx + np.log(np.exp(comp).sum(axis=1))
        return float(out[0]) if x.ndim == 1 else out

    def quartics_along(
        self, P0: npt.ArrayLike, P1: npt.ArrayLike, P2: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each component's Mahalanobis² along the parabola r(τ) = P2 τ² + P1 τ + P0.

        With y_k(τ) = L_k (r(τ) − μ_k) = A τ² + B τ + C, |y_k|² is the quartic
        (A·A) τ⁴ + 2(A·B) τ³ + (B·B + 2 A·C) τ² + 2(B·C) τ + C·C, so
        ``logpdf(r(τ)) = logsumexp_k(log_norm_k − ½ q_k(τ))`` exactly.

        Returns:
            ``(Q, log_norm)``: Q (5, K) the coefficients of τ⁰..τ⁴ per component; log_norm (K,)
            the log weight + Gaussian normaliser per component.
        """
        k = self._k
        V = np.array((P2, P1, P0), dtype=float) @ self._Lt
        V[2] -= self._muL  # rows: A, B, C stacked over the components, (3, 3K)
        V = V.reshape(3, k, 3)
        G = np.einsum("ikd,jkd->ijk", V, V)  # Gram matrix of A, B, C per component
        Q = np.array([G[2, 2], 2.0 * G[1, 2], G[1, 1] + 2.0 * G[0, 2], 2.0 * G[0, 1], G[0, 0]])
        return Q, self._log_norm

    def mahalanobis2(self, p: npt.ArrayLike, component: int = 0) -> float:
        """Squared Mahalanobis distance of ``p`` to one component."""
        d = np.asarray(p, dtype=float) - self.means[component]
        y = self._prec_chol[component] @ d
        return float(y @ y)

    # --- fitting -------------------------------------------------------------------------------
    @classmethod
    def fit(cls, points: npt.ArrayLike, k_max: int = GMM_COMPONENTS_MAX, seed: int = 0) -> ReachGmm:
        """EM fits with K = 1..k_max (full covariances), the lowest BIC chosen (paper Sec. III-D1).

        Args:
            points: (N, 3) catch positions in C [m], N ≥ 2 per component tried.
            k_max: largest K tried (capped at N // 4 so each component has data).
            seed: EM initialisation seed.
        """
        from sklearn.mixture import GaussianMixture

        X = np.asarray(points, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3:
            raise DataError(
                f"points must be an (N, 3) array of positions in C, got shape {X.shape}"
            )
        if not np.all(np.isfinite(X)):
            raise DataError("points contain NaN or inf")
        if X.shape[0] < 4:
            raise DataError(
                f"need at least 4 demonstration points to fit a mixture, got {X.shape[0]}"
            )
        if k_max < 1:
            raise ConfigError(f"k_max must be ≥ 1, got {k_max}")
        k_top = max(1, min(int(k_max), X.shape[0] // 4))
        table: list[dict[str, float]] = []
        best: Any = None
        best_bic = math.inf
        for k in range(1, k_top + 1):
            gm = GaussianMixture(
                n_components=k, covariance_type="full", random_state=seed, n_init=2, reg_covar=1e-6
            )
            gm.fit(X)
            bic = float(gm.bic(X))
            table.append({"k": k, "bic": bic})
            if bic < best_bic:
                best, best_bic = gm, bic
        return cls(
            best.weights_,
            best.means_,
            best.covariances_,
            bic=table,
            meta={"n_points": int(X.shape[0]), "seed": int(seed), "k_max": int(k_max)},
        )

    # --- files ---------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "frame": "C",
            "units": "m",
            "weights": self.weights.tolist(),
            "means": self.means.tolist(),
            "covariances": self.covariances.tolist(),
            "bic": [{"k": int(r["k"]), "bic": float(r["bic"])} for r in self.bic],
            "selected_k": self.n_components,
            **{k: v for k, v in self.meta.items() if k not in _RESERVED},
        }

    def save(self, path: str | Path) -> Path:
        """Write the versioned JSON file (creating parent folders)."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n")
        return p

    @classmethod
    def from_dict(cls, d: object, *, source: str = "<dict>") -> ReachGmm:
        def bad(msg: str) -> ArtifactError:
            return ArtifactError(f"{source}: not a usable reach GMM file: {msg}")

        if not isinstance(d, dict):
            raise bad("the top level must be a JSON object")
        if d.get("format") != FORMAT:
            raise bad(f"'format' must be {FORMAT!r}, got {d.get('format')!r}")
        if d.get("version") != VERSION:
            raise bad(
                f"version {d.get('version')!r} is not supported (this quadcatch reads version "
                f"{VERSION}); refit it with this version"
            )
        if d.get("frame") != "C" or d.get("units") != "m":
            raise bad(f"frame/units must be 'C'/'m', got {d.get('frame')!r}/{d.get('units')!r}")
        missing = [k for k in ("weights", "means", "covariances") if k not in d]
        if missing:
            raise bad(f"missing key(s) {', '.join(missing)}")
        try:
            w = np.asarray(d["weights"], dtype=float).reshape(-1)
            m = np.asarray(d["means"], dtype=float)
            c = np.asarray(d["covariances"], dtype=float)
        except (TypeError, ValueError) as exc:
            raise bad(f"weights/means/covariances must be numeric arrays ({exc})") from None
        problem = _check_arrays(w, m, c)
        if problem is not None:
            raise bad(problem)
        table = d.get("bic", [])
        if not isinstance(table, list) or not all(
            isinstance(r, dict) and "k" in r and "bic" in r for r in table
        ):
            raise bad('\'bic\' must be a list of {"k": ..., "bic": ...}')
        meta = {k: v for k, v in d.items() if k not in _RESERVED}
        return cls(
            w, m, c, bic=[{"k": int(r["k"]), "bic": float(r["bic"])} for r in table], meta=meta
        )

    @classmethod
    def load(cls, path: str | Path) -> ReachGmm:
        """Read a file written by :meth:`save`; raises :class:`ArtifactError` if unusable."""
        p = Path(path)
        try:
            text = p.read_text()
        except FileNotFoundError:
            raise ArtifactError(f"reach GMM file {p} does not exist") from None
        except OSError as exc:
            raise ArtifactError(f"cannot read reach GMM file {p}: {exc}") from None
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ArtifactError(
                f"{p}: not a usable reach GMM file: not valid JSON ({exc.msg} at line {exc.lineno})"
            ) from None
        return cls.from_dict(d, source=str(p))


_RESERVED = frozenset(
    {"format", "version", "frame", "units", "weights", "means", "covariances", "bic", "selected_k"}
)


def _check_arrays(w: np.ndarray, m: np.ndarray, c: np.ndarray) -> str | None:
    """What is wrong with the mixture's arrays, or None."""
    k = w.shape[0]
    if k < 1:
        return "at least one component is needed"
    if m.shape != (k, 3):
        return f"means must be ({k}, 3) for {k} weight(s), got {m.shape}"
    if c.shape != (k, 3, 3):
        return f"covariances must be ({k}, 3, 3), got {c.shape}"
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(m)) and np.all(np.isfinite(c))):
        return "weights, means and covariances must be finite"
    if np.any(w <= 0) or abs(float(w.sum()) - 1.0) > 1e-6:
        return f"weights must be > 0 and sum to 1, got {w.tolist()}"
    for i in range(k):
        if not np.allclose(c[i], c[i].T, atol=1e-12, rtol=1e-9):
            return f"covariance {i} is not symmetric"
        if np.any(np.linalg.eigvalsh(c[i]) <= 0):
            return f"covariance {i} is not positive definite"
    far = float(np.max(np.linalg.norm(m, axis=1)))
    wide = float(np.sqrt(np.max(np.diagonal(c, 0, 1, 2))))
    if far > MAX_REACH_M or wide > MAX_REACH_M:
        return (
            f"a reach mixture in C is in metres, within {MAX_REACH_M:g} m of the catch frame's "
            f"origin, but a mean lies {far:.3g} and a standard deviation reaches {wide:.3g} from "
            "it — was it fitted to positions in millimetres? Refit from metres with "
            "`quadcatch demos fit`"
        )
    return None


#: the front feet reach ≈ 0.2 m around C's origin and the camera sees a few metres; a mixture
#: mean or spread beyond this is in the wrong units (millimetres) or the wrong frame
MAX_REACH_M = 5.0


def gmm_json(path: str | Path | None) -> dict[str, Any]:
    """The reach-GMM file's JSON (for embedding into an episode log), validated by loading it."""
    load_gmm(path)
    p = Path(path) if path is not None else DEFAULT_GMM_PATH
    data: dict[str, Any] = json.loads(p.read_text(encoding="utf-8"))
    return data


def load_gmm(path: str | Path | None) -> ReachGmm:
    """The reach mixture from ``path`` (``None`` = the shipped default).

    Raises:
        ArtifactError / DataError / ConfigError (all :class:`~quadcatch.errors.InputError`): a
            missing or malformed file, named with how to fix it.
    """
    p = Path(path) if path is not None else DEFAULT_GMM_PATH
    hint = (
        "run `quadcatch demos collect` then `quadcatch demos fit` to make one"
        if path is None
        else "give an existing file written by `quadcatch demos fit`"
    )
    problem = input_problem(p)  # a folder, a FIFO, a device, a link to one: named as what it is
    if problem is not None:
        raise ArtifactError(f"GMM file {p} {problem}; {hint}")
    try:
        return ReachGmm.load(p)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ArtifactError(
            f"GMM file {p} is not a valid reach-GMM JSON ({type(exc).__name__}: {exc}); "
            "regenerate it with `quadcatch demos fit`"
        ) from None
