"""Every way the package derives seeds from a user's seed, in one place (numpy's
:class:`~numpy.random.SeedSequence` throughout). The schemes differ on purpose — each keeps the
throws of its experiment stable — so each has its own name:

* :func:`campaign_throw_seed` — throw ``i`` of a campaign: the ``i``-th child of
  ``SeedSequence(seed)``, so every method and every campaign length sees the same throw ``i``.
* :func:`sweep_throw_seed` — throw ``i`` of object ``k`` in a paired parameter sweep
  (``quadcatch tune t-thresh``).
* :func:`demonstration_seed` — attempt ``i`` of a demonstration collection: its episode seed and
  the operator's / aim's generator.
* :func:`episode_streams` — the independent streams one episode draws from its seed (throw,
  sensor, world, contact).
"""

from __future__ import annotations

import numpy as np

from quadcatch.errors import ConfigError


def campaign_throw_seed(seed: int, index: int) -> int:
    """The per-throw seed of throw ``index`` of a campaign with seed ``seed``: the first 32-bit
    word of the ``index``-th child of ``SeedSequence(seed)`` (identical to
    ``SeedSequence(seed).spawn(n)[index]`` for any n > index).

    Raises:
        ConfigError: a negative seed or index.
    """
    if seed < 0 or index < 0:
        raise ConfigError(f"seed and index must be ≥ 0, got seed={seed}, index={index}")
    child = np.random.SeedSequence(seed, spawn_key=(index,))
    return int(child.generate_state(1)[0])


def sweep_throw_seed(seed: int, obj_index: int, i: int) -> int:
    """Throw ``i`` of object ``obj_index`` in a paired sweep with seed ``seed`` (the same throw
    for every swept value)."""
    return int(np.random.SeedSequence([int(seed), int(obj_index), int(i)]).generate_state(1)[0])


def demonstration_seed(seed: int, i: int) -> tuple[int, np.random.Generator]:
    """(episode seed, operator/aim generator) of attempt ``i`` of a collection with ``seed``."""
    ss = np.random.SeedSequence([int(seed), int(i)])
    a, b = ss.spawn(2)
    return int(a.generate_state(1)[0]), np.random.default_rng(b)


def episode_streams(
    seed: int,
) -> tuple[np.random.Generator, np.random.Generator, int, np.random.Generator]:
    """Independent streams for the throw, the sensor, the world and the contact, from one
    episode seed (the first three are the children 0–2 they always were, so adding the contact
    stream changed no throw).

    Raises:
        ConfigError: a seed that is not an integer ≥ 0.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed must be an integer ≥ 0, got {seed!r}")
    ss = np.random.SeedSequence(int(seed))
    s_throw, s_sensor, s_world, s_contact = ss.spawn(4)
    return (
        np.random.default_rng(s_throw),
        np.random.default_rng(s_sensor),
        int(s_world.generate_state(1)[0]),
        np.random.default_rng(s_contact),
    )


def fault_stream(seed: int) -> np.random.Generator:
    """The episode's fault stream (:mod:`quadcatch.sim.faults`): SeedSequence child 4, so it
    is independent of the four streams of :func:`episode_streams` and leaves them unchanged."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed must be an integer ≥ 0, got {seed!r}")
    child = np.random.SeedSequence(int(seed), spawn_key=(4,))
    return np.random.default_rng(child)
