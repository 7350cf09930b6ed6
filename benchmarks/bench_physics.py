"""Speed and accuracy of the crane–load physics on the paper's work cycle.

Run from the repository root::

    python benchmarks/bench_physics.py [--repeats N] [--paper-repeats M] [--json PATH]

The workload is the paper's 90 s work cycle (:func:`crane_env.paper_cycle`) in a steady 20 m/s wind along
+x. In one run the script measures:

(a) ``rk4`` — ``crane_env.simulate(..., method="rk4")``: the fixed-step numba RK4 (2 sub-steps per
    0.1 s control period), the issue's yardstick; ``dp5`` — ``method="dp5"``, the fixed-step
    Dormand–Prince 5 the environments step (one step per control period), shown alongside;
(b) ``accurate`` — ``method="accurate"``: scipy DOP853 with rtol = atol = 1e-10. This run is also the
    reference solution for every error below;
(c) ``paper`` — ``method="paper"``: scipy RK45 with a 1 ms step cap (the paper's ode45 setting);
(d) ``core`` — :func:`crane_env.physics.integrators.rollout_rk4` called directly (no Python in the
    loop, no input validation, no sampling) over all 900 periods with ``n_sub = 2``, giving the cost
    of one RK4 sub-step (4 right-hand-side evaluations plus the RK4 arithmetic) and of one RHS
    evaluation. Its inputs are built with the same functions ``simulate`` uses, and the script checks
    that the states it returns are bit-identical to those of run (a);
(e) ``baseline`` — a fixed pure-numpy workload (200 products of 256×256 matrices, BLAS pinned to one
    thread like the physics, unless ``OPENBLAS_NUM_THREADS``/``OMP_NUM_THREADS``/``MKL_NUM_THREADS`` are
    set) as a yardstick of the machine's single-core speed in this very run.

How the times are taken: every callable is called once first (warm-up, so numba compilation and
caches are excluded), then timed ``N`` times with the garbage collector off; the *best* time is the
headline figure (the least disturbed by other processes on a shared machine), the median is shown for
an idea of the noise. Calls much shorter than 0.2 s are looped so one timed repeat lasts about 0.2 s,
and the per-call average of the loop is used (as :mod:`timeit` does). The ``paper`` run takes seconds,
so it is repeated fewer times (``--paper-repeats``) and its warm-up uses a 1 s cycle (it compiles the
same numba code).

How to read it:

* error columns: ``max|ΔC|`` is the largest distance, over the samples every 0.1 s, between the load's
  centre of mass C of the method and that of the reference; ``|ΔC(90 s)|`` the distance at the end;
* ``s/RHS``: wall time divided by the number of right-hand-side evaluations (``res.n_rhs``), i.e. the
  cost per evaluation including the solver's overhead (large for scipy, whose loop is Python);
* the ratios (speed-ups, and each time divided by the numpy baseline) are what compare across
  machines; absolute times depend on the CPU and on its load;
* PASS/FAIL against the targets: ``rk4`` at least 1000× faster than the paper's setting with an error
  at 90 s under 1 mm, and an RK4 sub-step in the numba core under 2 µs.

``--json PATH`` writes every number (and the machine description) to ``PATH``.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TypeVar

# The physics is single-threaded, and a multi-threaded BLAS on a small shared machine makes the numpy
# baseline swing by 10×: pin BLAS to one thread before numpy loads (an explicit setting wins).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np

try:
    import crane_env
except ImportError:  # not installed: run from a checkout
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import crane_env

import numba
import scipy

from crane_env.physics.integrators import rollout_rk4
from crane_env.simulation import plan_open_loop

T = TypeVar("T")

#: The scenario.
DURATION = crane_env.PAPER_CYCLE_DURATION  # s
WIND_SPEED = 20.0  # m/s, blowing toward +x
RK4_SUBSTEPS = 2  # simulate()'s default, and the environments'

#: Targets.
SPEEDUP_TARGET = 1000.0  # rk4 vs the paper's setting
ERROR_TARGET = 1e-3  # m, |ΔC| at 90 s
SUBSTEP_TARGET_US = 2.0  # µs per RK4 sub-step in the numba core

#: Timing.
MIN_REPEAT_TIME = 0.2  # s, short calls are looped to last about this long per repeat
MAX_LOOP = 10_000

#: The numpy baseline: BASELINE_COUNT products of BASELINE_SIZE² matrices.
BASELINE_COUNT = 200
BASELINE_SIZE = 256


@dataclass
class Timing:
    """Wall time of one callable, per call (s)."""

    best: float
    median: float
    repeats: int
    calls_per_repeat: int
    all: list[float] = field(default_factory=list)


@dataclass
class MethodResult:
    """One ``simulate`` method: its timing, work and error against the reference."""

    method: str
    timing: Timing
    n_rhs: int
    seconds_per_rhs: float
    max_error_m: float
    final_error_m: float
    n_samples: int


def time_call(fn: Callable[[], T], repeats: int, calls_per_repeat: int | None = None) -> tuple[Timing, T]:
    """Time ``fn`` (already warmed up): best and median per-call time over ``repeats`` repeats.

    Args:
        fn: the callable, without arguments.
        repeats: timed repeats (>= 1).
        calls_per_repeat: calls per repeat; None to choose it from one probe call so that a repeat lasts
            about ``MIN_REPEAT_TIME``.

    Returns:
        the timing and the value of the last call.
    """
    if calls_per_repeat is None:
        t0 = time.perf_counter()
        fn()
        probe = time.perf_counter() - t0
        calls_per_repeat = int(min(MAX_LOOP, max(1, math.ceil(MIN_REPEAT_TIME / max(probe, 1e-9)))))
    times: list[float] = []
    value: Any = None
    gc_was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(calls_per_repeat):
                value = fn()
            times.append((time.perf_counter() - t0) / calls_per_repeat)
    finally:
        if gc_was_enabled:
            gc.enable()
    return Timing(min(times), statistics.median(times), repeats, calls_per_repeat, times), value


def machine_info() -> dict[str, Any]:
    """Versions, CPU and load of the machine running the benchmark."""
    cpu_model = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu_model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        usable = os.cpu_count()
    try:
        load = list(os.getloadavg())
    except (AttributeError, OSError):
        load = None
    blas = "unknown"
    with contextlib.suppress(Exception):  # informational only: older numpy has no dict config
        cfg = np.show_config(mode="dicts")  # numpy >= 1.26
        blas = str(cfg["Build Dependencies"]["blas"].get("name", "unknown"))  # type: ignore[index]
    threads_env = {
        k: os.environ[k]
        for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
        if k in os.environ
    }
    return {
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "platform": platform.platform(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "crane_env": crane_env.__version__,
        "cpu_model": cpu_model,
        "cpu_count": os.cpu_count(),
        "cpus_usable": usable,
        "load_average_1_5_15min": load,
        "blas": blas,
        "thread_env": threads_env,
    }


def numpy_baseline(repeats: int) -> Timing:
    """Time BASELINE_COUNT products of two fixed BASELINE_SIZE² float64 matrices."""
    rng = np.random.default_rng(12345)
    a = rng.standard_normal((BASELINE_SIZE, BASELINE_SIZE))
    b = rng.standard_normal((BASELINE_SIZE, BASELINE_SIZE))
    out = np.empty_like(a)

    def work() -> None:
        for _ in range(BASELINE_COUNT):
            np.matmul(a, b, out=out)

    work()
    timing, _ = time_call(work, repeats, calls_per_repeat=1)
    return timing


def run_simulate(method: str, duration: float = DURATION) -> crane_env.SimulationResult:
    """The benchmarked call: the paper's cycle with the 20 m/s wind along x."""
    return crane_env.simulate(
        crane_env.paper_cycle(duration), duration=duration, wind_speed=WIND_SPEED, method=method
    )


def com_errors(res: crane_env.SimulationResult, ref: crane_env.SimulationResult) -> tuple[float, float]:
    """Largest and final distance (m) between the centres of mass of ``res`` and ``ref``."""
    if res.failure is not None or ref.failure is not None:
        raise RuntimeError(f"a run failed: {res.method}: {res.failure}, {ref.method}: {ref.failure}")
    if res.t.shape != ref.t.shape or not np.allclose(res.t, ref.t, rtol=0.0, atol=1e-9):
        raise RuntimeError(f"{res.method}: sample times differ from the reference's")
    err = np.linalg.norm(res.com - ref.com, axis=1)
    return float(err.max()), float(err[-1])


def core_inputs() -> tuple[tuple[Any, ...], int]:
    """The arguments of ``rollout_rk4`` for the benchmarked cycle, planned exactly as ``simulate`` plans them.

    Returns:
        the argument tuple and the number of control periods.
    """
    plan = plan_open_loop(crane_env.paper_cycle(DURATION), duration=DURATION, wind_speed=WIND_SPEED)
    args = (plan.y0, plan.q, plan.qd, plan.qdd, plan.winds, plan.model, plan.dt, RK4_SUBSTEPS)
    return args, plan.qdd.shape[0]


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def fmt_time(seconds: float) -> str:
    """A time with a readable unit."""
    if seconds >= 1.0:
        return f"{seconds:8.3f} s "
    if seconds >= 1e-3:
        return f"{seconds * 1e3:8.3f} ms"
    return f"{seconds * 1e6:8.3f} µs"


def _jsonable(obj: Any) -> Any:
    """NaN/inf to None so the file is strict JSON."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    return obj


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats per measurement (default 5)")
    parser.add_argument(
        "--paper-repeats",
        type=int,
        default=None,
        help="timed repeats of the slow paper setting (default min(repeats, 2))",
    )
    parser.add_argument("--json", type=Path, default=None, metavar="PATH", help="write all numbers as JSON")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    paper_repeats = min(args.repeats, 2) if args.paper_repeats is None else args.paper_repeats
    if paper_repeats < 1:
        parser.error("--paper-repeats must be >= 1")

    info = machine_info()
    print("crane-wind physics benchmark: paper work cycle, 90 s, wind 20 m/s along +x")
    print(
        f"python {info['python']} ({info['implementation']}), numpy {info['numpy']}, scipy {info['scipy']}, "
        f"numba {info['numba']}, crane_env {info['crane_env']}"
    )
    print(
        f"CPU: {info['cpu_model']}; {info['cpu_count']} logical CPUs ({info['cpus_usable']} usable); "
        f"BLAS {info['blas']}; load average {info['load_average_1_5_15min']}"
    )
    print(f"repeats: {args.repeats} (paper setting: {paper_repeats}); best of the repeats is reported\n")

    # (e) the machine yardstick, first while nothing else has warmed the caches differently
    base = numpy_baseline(args.repeats)
    gflops = 2.0 * BASELINE_SIZE**3 * BASELINE_COUNT / base.best / 1e9
    print(
        f"numpy baseline ({BASELINE_COUNT} × {BASELINE_SIZE}×{BASELINE_SIZE} matmul, "
        f"BLAS threads {os.environ.get('OPENBLAS_NUM_THREADS')}): best {fmt_time(base.best)}, "
        f"median {fmt_time(base.median)} ({gflops:.1f} GFLOP/s)\n"
    )

    # warm-up (numba compilation, caches); the reference solution is the accurate warm-up run
    results: dict[str, crane_env.SimulationResult] = {}
    results["rk4"] = run_simulate("rk4")
    results["dp5"] = run_simulate("dp5")
    results["accurate"] = run_simulate("accurate")
    run_simulate("paper", duration=1.0)  # same compiled code, 1 s instead of 90 s
    ref = results["accurate"]

    timings: dict[str, Timing] = {}
    for method in ("rk4", "dp5", "accurate"):
        timings[method], res = time_call(lambda m=method: run_simulate(m), args.repeats)
        if not np.array_equal(res.com, results[method].com):
            print(f"warning: {method} is not deterministic across calls", file=sys.stderr)
    timings["paper"], results["paper"] = time_call(lambda: run_simulate("paper"), paper_repeats, 1)

    methods: dict[str, MethodResult] = {}
    for method in ("rk4", "dp5", "accurate", "paper"):
        res, tm = results[method], timings[method]
        max_err, final_err = com_errors(res, ref)
        methods[method] = MethodResult(
            method=method,
            timing=tm,
            n_rhs=int(res.n_rhs),
            seconds_per_rhs=tm.best / res.n_rhs,
            max_error_m=max_err,
            final_error_m=final_err,
            n_samples=int(res.t.size),
        )

    # (d) the numba core alone
    core_args, n_periods = core_inputs()
    states, code, done = rollout_rk4(*core_args)  # warm-up
    identical = bool(code == 0 and done == n_periods and np.array_equal(states, results["rk4"].states))
    core_timing, _ = time_call(lambda: rollout_rk4(*core_args), args.repeats)
    n_substeps = n_periods * RK4_SUBSTEPS
    us_substep = core_timing.best / n_substeps * 1e6
    us_rhs = us_substep / 4.0

    # table
    header = (
        f"{'method':<9} {'best':>11} {'median':>11} {'loops×rep':>10} {'RHS evals':>10} "
        f"{'per RHS':>11} {'max|ΔC| [m]':>12} {'|ΔC(90s)| [m]':>14} {'÷ baseline':>11}"
    )
    print(header)
    print("-" * len(header))
    for m in methods.values():
        t = m.timing
        print(
            f"{m.method:<9} {fmt_time(t.best):>11} {fmt_time(t.median):>11} "
            f"{f'{t.calls_per_repeat}×{t.repeats}':>10} {m.n_rhs:>10d} {fmt_time(m.seconds_per_rhs):>11} "
            f"{m.max_error_m:>12.3e} {m.final_error_m:>14.3e} {t.best / base.best:>11.4f}"
        )
    t = core_timing
    print(
        f"{'core':<9} {fmt_time(t.best):>11} {fmt_time(t.median):>11} "
        f"{f'{t.calls_per_repeat}×{t.repeats}':>10} {4 * n_substeps:>10d} {fmt_time(us_rhs * 1e-6):>11} "
        f"{'(= rk4)' if identical else '(DIFFERS)':>12} {'':>14} {t.best / base.best:>11.4f}"
    )
    print("(reference = accurate; core = rollout_rk4 alone, 900 periods × 2 sub-steps)\n")

    rk4, acc, paper = methods["rk4"], methods["accurate"], methods["paper"]
    speedup_paper = paper.timing.best / rk4.timing.best
    speedup_acc = acc.timing.best / rk4.timing.best
    speedup_paper_core = paper.timing.best / core_timing.best
    speedup_acc_core = acc.timing.best / core_timing.best
    ok_speed = speedup_paper >= SPEEDUP_TARGET
    ok_error = rk4.final_error_m < ERROR_TARGET
    ok_substep = us_substep < SUBSTEP_TARGET_US
    print(f"speed-up rk4 vs paper setting : {speedup_paper:9.1f}×   (core alone: {speedup_paper_core:.1f}×)")
    print(f"speed-up rk4 vs accurate      : {speedup_acc:9.1f}×   (core alone: {speedup_acc_core:.1f}×)")
    print(
        f"RHS evaluations paper / rk4   : {paper.n_rhs / rk4.n_rhs:9.1f}×; "
        f"cost per RHS paper / rk4: {paper.seconds_per_rhs / rk4.seconds_per_rhs:.1f}×"
    )
    print(f"core: {us_substep:.3f} µs per RK4 sub-step, {us_rhs:.3f} µs per RHS evaluation (sub-step / 4)")
    if not identical:
        print("warning: the core's states differ from simulate(method='rk4'): its inputs are not the same")
    print()
    print(
        f"[{verdict(ok_speed)}] rk4 ≥ {SPEEDUP_TARGET:.0f}× faster than the paper setting: {speedup_paper:.1f}×"
    )
    print(
        f"[{verdict(ok_error)}] rk4 error at 90 s < {ERROR_TARGET * 1e3:.0f} mm: {rk4.final_error_m * 1e3:.4f} mm"
    )
    print(f"[{verdict(ok_substep)}] RK4 sub-step < {SUBSTEP_TARGET_US:.0f} µs: {us_substep:.3f} µs")

    if args.json is not None:
        report = {
            "scenario": {
                "duration_s": DURATION,
                "wind_speed_m_s": WIND_SPEED,
                "wind_direction_rad": 0.0,
                "rk4_substeps": RK4_SUBSTEPS,
                "sample_dt_s": 0.1,
            },
            "machine": info,
            "repeats": args.repeats,
            "paper_repeats": paper_repeats,
            "baseline": {
                "workload": f"{BASELINE_COUNT} x {BASELINE_SIZE}x{BASELINE_SIZE} float64 matmul",
                "timing_s": asdict(base),
                "gflops": gflops,
            },
            "methods": {
                k: {**asdict(v), "time_over_baseline": v.timing.best / base.best} for k, v in methods.items()
            },
            "core": {
                "function": "crane_env.physics.integrators.rollout_rk4",
                "periods": n_periods,
                "n_sub": RK4_SUBSTEPS,
                "timing_s": asdict(core_timing),
                "us_per_substep": us_substep,
                "us_per_rhs": us_rhs,
                "identical_to_simulate_rk4": identical,
                "time_over_baseline": core_timing.best / base.best,
            },
            "ratios": {
                "speedup_rk4_vs_paper": speedup_paper,
                "speedup_rk4_vs_accurate": speedup_acc,
                "speedup_core_vs_paper": speedup_paper_core,
                "speedup_core_vs_accurate": speedup_acc_core,
                "rhs_evals_paper_over_rk4": paper.n_rhs / rk4.n_rhs,
            },
            "targets": {
                "speedup_vs_paper": {"target": SPEEDUP_TARGET, "value": speedup_paper, "pass": ok_speed},
                "rk4_final_error_m": {"target": ERROR_TARGET, "value": rk4.final_error_m, "pass": ok_error},
                "us_per_substep": {"target": SUBSTEP_TARGET_US, "value": us_substep, "pass": ok_substep},
            },
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(_jsonable(report), indent=2) + "\n", encoding="utf-8")
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
