"""The fast RK4 against the accurate solver, and reproducibility of the compiled core."""

from __future__ import annotations

import numpy as np
import pytest

from crane_env import paper_cycle, simulate


@pytest.fixture(scope="module")
def cycle_runs() -> dict[str, object]:
    controls = paper_cycle()
    return {
        m: simulate(controls, duration=90.0, wind_speed=20.0, wind_direction=0.0, method=m) for m in ("accurate", "rk4")
    }


def test_rk4_matches_the_accurate_solver_on_the_paper_cycle(cycle_runs) -> None:
    """Paper cycle, 20 m/s wind: RK4 at 0.05 s stays within 1 mm of DOP853 (rtol = atol = 1e-10) over 90 s."""
    acc, rk4 = cycle_runs["accurate"], cycle_runs["rk4"]
    np.testing.assert_array_equal(acc.t, rk4.t)
    err = np.linalg.norm(acc.com - rk4.com, axis=1)
    assert err.max() < 1e-3, f"max |ΔC| = {err.max():.3e} m"
    np.testing.assert_allclose(acc.joints, rk4.joints, atol=1e-12)  # same actuator plan
    # the comparison is not vacuous: the load moved metres and swung tens of degrees
    assert np.ptp(acc.com[:, 0]) > 5.0 and np.degrees(acc.sway_angle.max()) > 10.0
    # and a coarse RK4 does show an error: the test can tell integrators apart
    coarse = simulate(paper_cycle(), duration=90.0, wind_speed=20.0, method="rk4", rk4_substeps=1)
    assert np.linalg.norm(acc.com - coarse.com, axis=1).max() > err.max()


def test_wind_changes_the_cycle(cycle_runs) -> None:
    calm = simulate(paper_cycle(), duration=90.0, method="rk4")
    shift = np.linalg.norm(cycle_runs["rk4"].com - calm.com, axis=1).max()
    assert shift > 0.05  # 20 m/s moves a 7 t box by centimetres at least


def test_rk4_is_bitwise_reproducible() -> None:
    a = simulate(paper_cycle(), duration=30.0, wind_speed=15.0, wind_direction=1.0, method="rk4")
    b = simulate(paper_cycle(), duration=30.0, wind_speed=15.0, wind_direction=1.0, method="rk4")
    assert np.array_equal(a.states, b.states)
