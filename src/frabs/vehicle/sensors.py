"""Sensor noise for the compiled loop: a small seeded generator and the noise model.

Each run owns its generator state (two uint64 words), seeded from
``numpy.random.SeedSequence``, so runs are reproducible and independent of one
another whatever the order or the process they run in. The generator is
SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
generators", OOPSLA 2014); normal deviates come from the Box-Muller transform,
both values of each pair used.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2^-53


def rng_state(seed: int | np.random.SeedSequence) -> np.ndarray:
    """Generator state for a seed: [counter, cached normal flag, cached normal bits]."""
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    state = np.zeros(3, dtype=np.uint64)
    state[0] = seq.generate_state(1, dtype=np.uint64)[0]
    return state


@nb.njit(cache=True, inline="always")
def _next_u64(state):
    state[0] += _GOLDEN
    z = state[0]
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@nb.njit(cache=True, inline="always")
def uniform(state):
    """A uniform deviate in (0, 1)."""
    return ((_next_u64(state) >> np.uint64(11)) + 0.5) * _TO_UNIT


@nb.njit(cache=True, inline="always")  # nine a step in the loop: no call for each
def normal(state):
    """A standard normal deviate."""
    if state[1] != 0:
        state[1] = np.uint64(0)
        return state[2:3].view(np.float64)[0]
    u1 = uniform(state)
    u2 = uniform(state)
    radius = math.sqrt(-2.0 * math.log(u1))
    angle = 2.0 * math.pi * u2
    state[2:3].view(np.float64)[0] = radius * math.sin(angle)
    state[1] = np.uint64(1)
    return radius * math.cos(angle)
