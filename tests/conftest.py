"""Test-session setup: thread caps, and the order and grouping of tests for pytest-xdist.

``pytest`` runs on every core (``-n auto --dist loadgroup`` in pyproject.toml; ``-n 0`` runs serially).
Two things make that fast and safe:

* one numba/BLAS/OpenMP/torch thread per process unless the environment says otherwise, so that N
  workers on N cores do not oversubscribe them (subprocesses the tests start inherit the cap; the
  test of numba's thread counts starts its own child with two threads).
* the slowest tests are handed out first (longest first keeps both workers busy to the end), and the
  tests that share an expensive module-scoped fixture (a training run, a rendering) run together on
  one worker, so that it is built once, not once per worker. Every other test is its own unit of
  work, so the two workers stay balanced.
"""

from __future__ import annotations

import os

# before anything imports numpy, torch or numba (conftest is imported before the test modules)
for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest

#: module-scoped fixtures that are expensive (a training run, the paper's 20 simulations, a wheel, a
#: benchmark): the tests that request one (directly or through another fixture) form a group, run
#: together on one worker, so that the fixture is built once, not once per worker
SHARED_FIXTURES = ("ppo_run", "sac_run", "reproduction", "records", "wheel", "zoo_run")

#: the slowest tests, longest first (seconds in a 2-worker run on a shared machine at load 6-9, so
#: several times their time on idle cores); each a prefix of a node id's file::name, so that all
#: parametrisations match. A name that no longer exists is harmless: its tests are simply not moved forward. The command
#: lines run in-process (tests/inprocess.py), so what is left slow is mostly what starts processes:
#: Ray, the cold numba compiles, signals.
SLOW_FIRST = (
    "test_sweep.py::test_smoke_sweep_interrupted_then_resumed",  # 371: Ray Tune, two trials, resumed
    "test_reproducibility.py::",  # 172: two cold numba compiles at once, in subprocesses
    "test_sweep.py::test_results_csv_gives_the_reason",  # 78: Ray in a subprocess
    "test_vector_env.py::test_thread_counts",  # 74: a child process, three thread settings
    "test_rllib.py::",  # 66: Ray and RLlib in a subprocess
    "test_mixture.py::test_rl_zoo3_trains_every_block_with_its_hyperparameters[hyperparams/ppo.yml:CraneWindMixture",  # 54
    "test_integrators.py::test_t_reached",  # 50
    "test_paper.py::",  # 49 with the reproduction fixture (one worker)
    "test_clock_schedule.py::test_train_py_trains_a_schedule",  # 41
    "test_experiments.py::test_the_lqr_design_scripts",  # 40
    "test_train.py::test_ctrl_c",  # 34: train.py in a subprocess, SIGINT
    "test_fault_training.py::test_resume",  # 30 with their training fixture (one worker)
    "test_train.py::test_select_checkpoint",  # 31
    "test_env.py::test_subproc_vec_env_works",  # 28
    "test_fault_training.py::test_sigkill",  # 28: a subprocess, killed mid-save
    "test_train.py::test_same_seed_same_model",  # 28: one of its two runs in a subprocess
    "test_lqr_kernel.py::",  # 45 in all
    "test_clock_schedule.py::",  # 17
    "test_mixture.py::test_rl_zoo3_trains",  # 16 and less
    "test_fault_training.py::test_sac_resume",  # 14 with its training fixture
    "test_train.py::",  # the wheel fixture; short in-process runs
    "test_fuzz.py::",
    "test_experiments.py::",
    "test_fault_training.py::",
    "test_benchmark.py::",
    "test_classical.py::",
)


def _rank(item: pytest.Item) -> int:
    name = f"{item.path.name}::{item.name}"
    return next((k for k, prefix in enumerate(SLOW_FIRST) if name.startswith(prefix)), len(SLOW_FIRST))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Slowest first; the tests of a file that share an expensive fixture in one xdist group, kept
    together (at the rank of the group's slowest) so that a serial run builds the fixture once too.
    The sort is stable: otherwise collection order. Runs in every worker, the same way."""
    group: dict[pytest.Item, str] = {}
    group_rank: dict[str, int] = {}
    for item in items:
        shared = [f for f in SHARED_FIXTURES if f in item.fixturenames]  # the closure of its fixtures
        if shared:
            name = group[item] = f"{item.path.stem}:{shared[0]}"
            group_rank[name] = min(group_rank.get(name, len(SLOW_FIRST)), _rank(item))
            item.add_marker(pytest.mark.xdist_group(name))
    items.sort(
        key=lambda item: (group_rank[group[item]], group[item]) if item in group else (_rank(item), "")
    )
