"""Where an env-step's time goes: the compiled parts of one step, and the vector env's call split.

    python benchmarks/bench_kernel.py [--repeats 5] [--num-envs 1024]

Part 1 times, in compiled loops over a mid-episode state of the paper scenario (best of the repeats),
one whole :func:`crane_env.envs.task.step_one` and its pieces: the Dormand–Prince 5 period
(:func:`~crane_env.physics.integrators.dp5_period`), one right-hand side, the end-of-step measurement
(observation, info and checks, with the integrator's last stage reused) and one period of the wind
process; each also as a share of the whole step, measured in the same run.

Part 2 steps ``CraneWindVectorEnv(num_envs)`` with random actions (episodes end and reset as they do in
the speed benchmark) and splits the wall time of a call into the numba kernel, the resets of finished
episodes, the info dict and the rest (validation, buffers, termination flags).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

try:
    import crane_env  # noqa: F401
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from crane_env.envs import task
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.physics.dynamics import AUX_SIZE, STATE_SIZE, rhs
from crane_env.physics.integrators import DP5_SCRATCH_ROWS, dp5_period
from crane_env.physics.params import MODEL_SIZE
from crane_env.physics.wind import WIND_PARAMS_SIZE, WIND_STATE_SIZE, wind_advance, wind_at


@njit(cache=True)
def _loop_step(state, episode, streams, config, action, obs, info, scratch, n):
    s0, r0 = state.copy(), streams.copy()
    acc = 0.0
    for _ in range(n):
        state[:] = s0
        streams[:] = r0
        r, _ = task.step_one(state, episode, streams, config, action, obs, info, scratch)
        acc += r
    return acc


@njit(cache=True)
def _loop_dp5(y, q, qd, qdd, wind, model, k, aux, n):
    y0 = y.copy()
    acc = 0
    for _ in range(n):
        y[:] = y0
        acc += dp5_period(y, q, qd, qdd, wind, model, 0.1, 1, k, aux)
    return acc


@njit(cache=True)
def _loop_rhs(y, q, qd, qdd, wind, model, dy, aux, n):
    acc = 0.0
    for j in range(n):
        y[0] += 1e-12  # a new state each time, so nothing is hoisted out of the loop
        rhs(0.05, y, q, qd, qdd, wind, model, dy, aux)
        acc += dy[3]
    return acc


@njit(cache=True)
def _loop_measure(state, episode, config, obs, info, scratch, streams, n):
    acc = 0
    for _ in range(n):
        state[0] += 1e-12
        acc += task._measure(
            state,
            episode,
            config,
            scratch[task._QDD : task._QDD + 4],
            scratch[task._WIND : task._WIND + 3],
            obs,
            info,
            scratch,
            streams,
            True,
        )
    return acc


@njit(cache=True)
def _loop_wind(wp, ws, streams, n):
    acc = 0.0
    for j in range(n):
        wind_advance(wp, ws, streams, j * 0.1)
        w = wind_at(wp, ws, j * 0.1)
        acc += w[0]
    return acc


def best_ns(fn, args: tuple, n: int, repeats: int) -> float:
    fn(*args, 10)  # compile / warm up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(*args, n)
        best = min(best, (time.perf_counter() - t0) / n * 1e9)
    return best


def kernel_parts(repeats: int) -> None:
    venv = CraneWindVectorEnv(1)
    venv.reset(seed=0)
    for _ in range(30):  # into the slewing: the joints and the load move
        venv.step(np.array([[0.5, 0.3, -0.2, 0.1]], np.float32))
    state, episode, streams = venv._states[0].copy(), venv._episodes_arr[0].copy(), venv._streams[0].copy()
    obs, info, scratch = venv._obs[0].copy(), venv._infos[0].copy(), venv._scratch[0].copy()
    action = np.array([0.5, 0.3, -0.2, 0.1])
    y = state[task.S_Y : task.S_Y + STATE_SIZE].copy()
    q, qd = state[task.S_Q : task.S_Q + 4].copy(), state[task.S_QD : task.S_QD + 4].copy()
    qdd, wind = np.array([0.01, 0.02, -0.01, 0.03]), np.array([10.0, 2.0, 0.5])
    model = episode[task.E_MODEL : task.E_MODEL + MODEL_SIZE].copy()
    k, aux, dy = np.zeros((DP5_SCRATCH_ROWS, STATE_SIZE)), np.zeros(AUX_SIZE), np.zeros(STATE_SIZE)
    wp = episode[task.E_WIND : task.E_WIND + WIND_PARAMS_SIZE].copy()
    ws = state[task.S_WIND_PROC : task.S_WIND_PROC + WIND_STATE_SIZE].copy()
    n = 100_000
    step = best_ns(
        _loop_step, (state, episode, streams, venv._config, action, obs, info, scratch), n, repeats
    )
    rows = [
        ("step_one (whole env-step)", step),
        ("dp5_period (7 RHS)", best_ns(_loop_dp5, (y.copy(), q, qd, qdd, wind, model, k, aux), n, repeats)),
        (
            "  one RHS, called alone",
            best_ns(_loop_rhs, (y.copy(), q, qd, qdd, wind, model, dy, aux), n, repeats),
        ),
        (
            "end-of-step measurement",
            best_ns(
                _loop_measure,
                (state.copy(), episode, venv._config, obs, info, scratch, venv._streams[0].copy()),
                n,
                repeats,
            ),
        ),
        ("wind process, one period", best_ns(_loop_wind, (wp, ws, streams.copy()), n, repeats)),
    ]
    print(f"{'compiled part':30s} {'ns (best)':>10s} {'share of step':>14s}")
    for name, ns in rows:
        print(f"{name:30s} {ns:10.0f} {ns / step:13.0%}")


def vector_split(num_envs: int, calls: int) -> None:
    venv = CraneWindVectorEnv(num_envs)
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (16, num_envs, 4)).astype(np.float32)
    for k in range(100):  # warm up, and let episodes start ending
        venv.step(actions[k % 16])
    spent = {"kernel": 0.0, "resets": 0.0, "info dict": 0.0}

    def timed(name: str, fn):
        def wrapper(*a, **kw):
            t0 = time.perf_counter()
            out = fn(*a, **kw)
            spent[name] += time.perf_counter() - t0
            return out

        return wrapper

    venv._step_batch = timed("kernel", venv._step_batch)
    venv._reset_many = timed("resets", venv._reset_many)
    venv._batch_info = timed("info dict", venv._batch_info)
    resets = 0
    t0 = time.perf_counter()
    for k in range(calls):
        resets += int(venv._needs_reset.sum())
        venv.step(actions[k % 16])
    total = time.perf_counter() - t0
    print(
        f"\nvector env, N = {num_envs}, {calls} calls, {resets / (calls * num_envs):.2%} of episodes reset per step"
    )
    print(f"{'part of a call':30s} {'us per call':>12s} {'ns per env-step':>16s} {'share':>7s}")
    parts = [*spent.items(), ("rest (Python)", total - sum(spent.values())), ("total", total)]
    for name, sec in parts:
        print(f"{name:30s} {sec / calls * 1e6:12.0f} {sec / calls / num_envs * 1e9:16.0f} {sec / total:7.0%}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--calls", type=int, default=300)
    args = parser.parse_args(argv)
    kernel_parts(args.repeats)
    vector_split(args.num_envs, args.calls)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
