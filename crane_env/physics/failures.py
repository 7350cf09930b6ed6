"""Every way a run can end early, as one table: the codes the compiled kernels return and their names.

The physics core (:mod:`.integrators`) reports the first four; the tasks above it
(:mod:`crane_env.envs.task`) add the task's own limits. ``simulate()``'s ``failure`` and the
environments' ``info["failure"]`` are names from this one table.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "FAILURES",
    "FAILURE_NAMES",
    "FAIL_GROUND",
    "FAIL_NONE",
    "FAIL_NONFINITE",
    "FAIL_SLACK",
    "FAIL_SWAY",
    "FAIL_SWAY_LIMIT",
    "failure_name",
    "failure_names",
]

FAIL_NONE = 0
FAIL_SLACK = 1
FAIL_NONFINITE = 2
FAIL_SWAY_LIMIT = 3
FAIL_SWAY = 4
FAIL_GROUND = 5

#: (code, name, meaning); the name is what ``info["failure"]`` and ``simulate()`` report.
FAILURES: tuple[tuple[int, str | None, str], ...] = (
    (FAIL_NONE, None, "no failure"),
    (FAIL_SLACK, "slack_rope", "the rope tension went negative: the rope would have to push"),
    (FAIL_NONFINITE, "non_finite", "a state, observation or reward value became NaN or infinite"),
    (
        FAIL_SWAY_LIMIT,
        "sway_limit",
        "sway beyond the model's 85° range (minimal coordinates are singular at 90°)",
    ),
    (FAIL_SWAY, "sway", "sway above the task's limit (``max_sway``, 30° by default)"),
    (FAIL_GROUND, "ground", "a corner of the box at or below the ground, z = 0"),
)

#: Failure code -> name (None for no failure).
FAILURE_NAMES: dict[int, str | None] = {code: name for code, name, _ in FAILURES}


def failure_name(code: int) -> str | None:
    """The name of a failure code; unknown positive codes count as ``"non_finite"``."""
    code = int(code)
    if code <= 0:
        return None
    return FAILURE_NAMES.get(code, "non_finite")


_NAME_TABLE = np.array(
    [FAILURE_NAMES.get(c, "non_finite") for c in range(max(FAILURE_NAMES) + 1)], dtype=object
)


def failure_names(codes: np.ndarray) -> np.ndarray:
    """:func:`failure_name` of an array of codes, vectorised (an object array of names or None)."""
    c = np.asarray(codes).astype(np.int64)
    if c.size and (c.min() < 0 or c.max() >= len(_NAME_TABLE)):  # never from the kernels; be safe
        c = np.clip(c, 0, len(_NAME_TABLE) - 1)
    return _NAME_TABLE[c]
