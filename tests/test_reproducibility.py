"""Bitwise reproducibility across processes: a fresh compile, numba's on-disk cache, another CPU.

The in-process tests (``test_env.py``, ``test_vector_env.py``) run the same seed twice in one
process, so both runs use the same compiled code. A user compares runs across processes: the first
run after an install compiles the core, later ones load it from numba's cache, and another machine
compiles it for another CPU. With fast-math ``contract`` in the core, LLVM fused multiplies and adds
into FMA differently in the freshly compiled and in the cached code (trajectories 1e-15 m apart,
measured 2026-12-17), so these tests ask for the same bits from a cold cache, a warm cache and a CPU
without FMA or AVX (``NUMBA_CPU_NAME=generic``). Each cold run compiles the env's kernels (about
30 s); the two cold runs go at once.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

#: one noisy-track episode start (sensors and dead time included) under seeded random commands; prints
#: the SHA-256 of every observation, reward and true load state
_EPISODE = """
import hashlib
import gymnasium as gym
import numpy as np
import crane_env  # noqa: F401
env = gym.make("CraneWindNoisy-v0")
obs, info = env.reset(seed=1003)
rng = np.random.default_rng(0)
digest = hashlib.sha256(obs.tobytes())
for _ in range(300):
    obs, reward, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, size=4))
    digest.update(obs.tobytes())
    digest.update(np.float64(reward).tobytes())
    for key in ("load_com", "load_velocity", "bryant", "omega", "tip", "wind_force"):
        digest.update(np.asarray(info[key]).tobytes())
    if terminated or truncated:
        break
print(digest.hexdigest())
"""


def _start(cache: Path, **extra: str) -> subprocess.Popen[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "OMP_NUM_THREADS": "1", **extra}
    return subprocess.Popen(
        [sys.executable, "-c", _EPISODE], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _digest(proc: subprocess.Popen[str]) -> str:
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-2000:]
    return out.strip()


def test_same_bits_from_a_fresh_compile_the_cache_and_a_generic_cpu(tmp_path: Path) -> None:
    host_cache, generic_cache = tmp_path / "host", tmp_path / "generic"
    cold = _start(host_cache)  # compiles, and writes the cache
    generic = _start(generic_cache, NUMBA_CPU_NAME="generic")  # compiled without FMA or AVX
    cold_digest, generic_digest = _digest(cold), _digest(generic)
    assert any(host_cache.rglob("*.nbi")), "the cold run wrote no numba cache: the check below is void"
    warm_digest = _digest(_start(host_cache))  # loads the cached code
    assert len(cold_digest) == 64
    assert warm_digest == cold_digest
    assert generic_digest == cold_digest
