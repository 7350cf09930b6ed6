"""Counter-free random streams for compiled code: SplitMix64 words, uniforms, normals, exponentials.

The wind process draws its turbulence and gusts *inside* the compiled step, period by period, so an
episode's wind costs nothing until it is used and a batch of environments draws it in parallel. Each
stream is one ``uint64`` word of state in a caller-owned array (``state[i]``), seeded from the env's
``np_random`` at every reset (:func:`seed_streams`), so all randomness still flows from that
generator and a seed still fixes the trajectory bitwise.

SplitMix64 (Steele, Lea & Flood 2014; the seeder of the xoshiro family and Java's
``SplittableRandom``) passes BigCrush, has period 2⁶⁴ and needs one add and a few multiplies and
shifts per word. Normals come from Marsaglia's polar method, both of a pair used; exponentials by
inversion.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["exponential", "next_word", "normal_pair", "normals", "seed_streams", "uniform", "uniforms"]

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2^-53


def seed_streams(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` stream states drawn from ``rng`` (uint64 array); the one place the streams are seeded.

    Raw 64-bit words of ``rng``'s bit generator: uniform over all states, and 10× cheaper than
    ``Generator.integers`` on a reset's hot path."""
    return rng.bit_generator.random_raw(n)


@njit(cache=True, error_model="numpy")
def next_word(state: np.ndarray, i: int) -> np.uint64:
    """The next 64-bit word of stream ``i`` (advances ``state[i]``)."""
    z = state[i] + _GAMMA
    state[i] = z
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@njit(cache=True, error_model="numpy")
def uniform(state: np.ndarray, i: int) -> float:
    """Uniform on [0, 1) with 53 random bits."""
    return float(next_word(state, i) >> _S11) * _TWO_M53


@njit(cache=True, error_model="numpy")
def normal_pair(state: np.ndarray, i: int) -> tuple[float, float]:
    """Two independent standard normals (Marsaglia's polar method)."""
    while True:
        u = 2.0 * uniform(state, i) - 1.0
        v = 2.0 * uniform(state, i) - 1.0
        s = u * u + v * v
        if 0.0 < s < 1.0:
            m = math.sqrt(-2.0 * math.log(s) / s)
            return u * m, v * m


@njit(cache=True, error_model="numpy")
def exponential(state: np.ndarray, i: int) -> float:
    """Unit-rate exponential (inversion of 1 − U, which lies in (0, 1])."""
    return -math.log(1.0 - uniform(state, i))


@njit(cache=True, error_model="numpy")
def uniforms(state: np.ndarray, i: int, n: int) -> np.ndarray:
    """``n`` draws of :func:`uniform` (for tests and users)."""
    out = np.empty(n)
    for k in range(n):
        out[k] = uniform(state, i)
    return out


@njit(cache=True, error_model="numpy")
def normals(state: np.ndarray, i: int, n: int) -> np.ndarray:
    """``n`` standard normals, pairs of :func:`normal_pair` in order (for tests and users)."""
    out = np.empty(n)
    for k in range(0, n, 2):
        a, b = normal_pair(state, i)
        out[k] = a
        if k + 1 < n:
            out[k + 1] = b
    return out
