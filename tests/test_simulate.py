"""The public simulate() API: sampling, options, and refusal of bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import crane_env
from crane_env import CraneParams, LoadParams, paper_cycle, simulate


def test_result_arrays_are_sampled_from_zero_to_duration() -> None:
    res = simulate(duration=2.0, sample_dt=0.25)
    np.testing.assert_allclose(res.t, np.arange(9) * 0.25)
    for name in (
        "com",
        "attachment",
        "tip",
        "bryant",
        "omega",
        "wind_force",
        "attachment_velocity",
        "com_velocity",
    ):
        assert getattr(res, name).shape == (9, 3), name
    for name in ("tension", "effective_area", "sway_angle", "energy"):
        assert getattr(res, name).shape == (9,), name
    assert res.joints.shape == (9, 4) and res.failure is None and res.method == "accurate"
    # the default: boom at rest at the start pose, load hanging straight down, attachment on top
    np.testing.assert_allclose(res.joints, np.tile(CraneParams().start_pose, (9, 1)))
    np.testing.assert_allclose(res.attachment - res.com, [[0, 0, 1.0]] * 9, atol=1e-12)


def test_callable_and_array_controls_agree() -> None:
    cycle = paper_cycle(duration=5.0)
    a = simulate(cycle, duration=5.0, method="rk4")
    b = simulate(lambda t: cycle[round(t / 0.1)], duration=5.0, method="rk4")
    assert np.array_equal(a.states, b.states)
    # commands beyond ±1 are clipped, as the actuators would
    c = simulate(2.0 * cycle, duration=5.0, method="rk4")
    assert np.array_equal(a.states, c.states)


def test_wind_direction_and_absolute_vs_relative() -> None:
    along_y = simulate(duration=3.0, wind_speed=15.0, wind_direction=math.pi / 2)
    assert along_y.wind_force[0, 1] > 0 and abs(along_y.wind_force[0, 0]) < 1e-9
    absolute = simulate(duration=3.0, wind_speed=15.0, relative_wind=False)
    relative = simulate(duration=3.0, wind_speed=15.0)
    assert absolute.wind_force[0, 0] == pytest.approx(relative.wind_force[0, 0])  # load at rest at t = 0
    assert not np.allclose(absolute.com, relative.com, atol=1e-6)  # damping differs once it moves


def test_fixed_area_keeps_the_initial_area() -> None:
    case = crane_env.PAPER_PENDULUMS["spatial"]
    kw = {
        "duration": 5.0,
        "wind_speed": 10.0,
        "relative_wind": False,
        "initial_offset": case.offset,
        "initial_velocity": case.velocity,
    }
    fixed = simulate(fixed_area=True, **kw)
    variable = simulate(**kw)
    load = LoadParams()
    np.testing.assert_allclose(fixed.effective_area, load.width * load.height)
    assert np.ptp(variable.effective_area) > 0.1


def test_initial_state_is_what_was_asked() -> None:
    res = simulate(
        duration=1.0,
        initial_offset=(1.0, 0.0, -4.89898),
        initial_velocity=(0.0, 2.83016, 0.0),
        initial_bryant=(0.1, 0.2, 0.3),
        initial_omega=(0.0, 0.0, 0.5),
    )
    np.testing.assert_allclose(res.attachment[0] - res.tip[0], [1.0, 0.0, -4.89898], atol=1e-5)
    np.testing.assert_allclose(res.attachment_velocity[0], [0.0, 2.83016, 0.0], atol=1e-12)
    np.testing.assert_allclose(res.bryant[0], [0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(res.omega[0], [0.0, 0.0, 0.5])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"duration": 0.0}, "duration"),
        ({"duration": 1.05}, "duration"),
        ({"duration": float("nan")}, "duration"),
        ({"duration": 1.0, "wind_speed": -1.0}, "wind_speed"),
        ({"duration": 1.0, "wind_speed": float("inf")}, "wind_speed"),
        ({"duration": 1.0, "wind_direction": float("nan")}, "wind_direction"),
        ({"duration": 1.0, "method": "euler"}, "method"),
        ({"duration": 1.0, "sample_dt": 0.0}, "sample_dt"),
        ({"duration": 1.0, "sample_dt": 0.05, "method": "rk4"}, "sample_dt"),
        ({"duration": 1.0, "rtol": 0.0}, "rtol"),
        ({"duration": 1.0, "substeps": 0}, "substeps"),
        ({"duration": 1.0, "initial_offset": (0.0, 0.0, -4.0)}, "initial_offset"),
        ({"duration": 1.0, "initial_offset": (0.0, 0.0, 5.0)}, "initial_offset"),
        ({"duration": 1.0, "initial_offset": (1.0, 0.0)}, "initial_offset"),
        (
            {"duration": 1.0, "initial_offset": (0.5, 0.0, -4.97494), "initial_velocity": (0.1, 0.0, 0.0)},
            "initial_velocity",
        ),
        ({"duration": 1.0, "initial_velocity": (0.0, 0.0, 0.3)}, "initial_velocity"),
        ({"duration": 1.0, "initial_bryant": (0.0, float("nan"), 0.0)}, "initial_bryant"),
        ({"duration": 1.0, "initial_omega": (0.0, 0.0)}, "initial_omega"),
        ({"duration": 1.0, "load": "box"}, "load"),
        ({"duration": 1.0, "crane": {}}, "crane"),
    ],
)
def test_bad_arguments_raise_naming_the_argument(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"^{field}"):
        simulate(**kwargs)


@pytest.mark.parametrize("controls", [np.zeros((5, 4)), np.zeros((20, 3)), np.full((20, 4), np.nan)])
def test_bad_controls_raise(controls: np.ndarray) -> None:
    with pytest.raises(ValueError, match="^controls"):
        simulate(controls, duration=1.0)
