"""The compiled random streams behind the wind: the SplitMix64 reference, the distributions, seeding."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from crane_env.physics.prng import exponential, next_word, normals, seed_streams, uniforms


def test_splitmix64_reference_words() -> None:
    # the published output of splitmix64.c for the seed 1234567
    state = np.array([1234567], dtype=np.uint64)
    words = [int(next_word(state, 0)) for _ in range(5)]
    assert words == [
        6457827717110365317,
        3203168211198807973,
        9817491932198370423,
        4593380528125082431,
        16408922859458223821,
    ]


def test_streams_are_independent_words_of_one_array() -> None:
    state = np.array([7, 7, 9], dtype=np.uint64)
    a = next_word(state, 0)
    assert next_word(state, 1) == a  # same seed, same word; the other stream did not move
    assert state[2] == 9


@pytest.mark.parametrize("seed", [1, 2**63 + 5])
def test_uniform_normal_and_exponential_distributions(seed: int) -> None:
    n = 200_000
    u = uniforms(np.array([seed], dtype=np.uint64), 0, n)
    assert u.min() >= 0.0 and u.max() < 1.0
    assert stats.kstest(u, "uniform").pvalue > 1e-3
    z = normals(np.array([seed], dtype=np.uint64), 0, n)
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 0.01  # the two of a polar pair are independent
    state = np.array([seed], dtype=np.uint64)
    e = np.array([exponential(state, 0) for _ in range(20_000)])
    assert stats.kstest(e, "expon").pvalue > 1e-3


def test_seeding_comes_from_the_generator() -> None:
    a = seed_streams(np.random.default_rng(3), 2)
    b = seed_streams(np.random.default_rng(3), 2)
    c = seed_streams(np.random.default_rng(4), 2)
    assert a.dtype == np.uint64 and np.array_equal(a, b) and not np.array_equal(a, c)
    assert not np.array_equal(normals(a.copy(), 0, 10), normals(c.copy(), 0, 10))
