"""The training-only layers a YAML block names in rl-zoo3's keys: ``vec_env_wrapper`` (a residual,
the progress shaping, the settle-time reward, the plain policies' bonus and features),
``env_wrapper`` (a clock schedule) and ``callback`` (an exploration schedule, a start curriculum).
Each reader returns the layer's keyword arguments, validated, or None; ValueError names the key.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

from .clock_schedule import SCHEDULE_WRAPPER

__all__ = [
    "CALLBACKS",
    "RESIDUAL_WRAPPER",
    "SETTLE_WRAPPER",
    "SHAPING_WRAPPER",
    "TRAINING_WRAPPERS",
    "callbacks_of",
    "import_name",
    "make_callbacks",
    "residual_of",
    "schedule_of",
    "settle_of",
    "shaping_of",
    "training_wrappers_of",
]


#: rl-zoo3's name for the residual wrapper (``vec_env_wrapper``), see :func:`residual_of`.
RESIDUAL_WRAPPER = "agents.learning.residual.ResidualVecEnv"


#: rl-zoo3's name for the training-only reward wrapper (``vec_env_wrapper``), see :func:`shaping_of`.
SHAPING_WRAPPER = "agents.learning.progress_shaping.ProgressShapingVecEnv"


#: rl-zoo3's name for the training-only settle-time reward (``vec_env_wrapper``), see :func:`settle_of`.
SETTLE_WRAPPER = "agents.learning.settle_reward.SettleTimeRewardVecEnv"


#: Further ``vec_env_wrapper`` entries, each built as ``cls(batch, **kwargs)`` on the training batch and
#: on the evaluation batch with the overrides given here (the same layers, which SB3's evaluation walks
#: to copy the normalisation): a training-only reward bonus (0 in the evaluation) and the plain
#: policies' observation transform (the same in both; the agent applies it too, from run.json).
TRAINING_WRAPPERS: dict[str, dict[str, Any]] = {
    "agents.learning.circle_bonus.CircleBonusVecEnv": {"bonus": 0.0},
    "agents.learning.observation_features.ErrorFeatureVecEnv": {},
}


#: The training-only callbacks a block's ``callback`` key (rl-zoo3's) may name, with their keyword
#: arguments; they see the model, not the evaluation.
CALLBACKS = (
    "agents.learning.log_std_schedule.LogStdSchedule",
    "agents.learning.start_curriculum.StartCurriculum",
)


def _wrapper_entries(hp: dict[str, Any], key: str) -> list[Any]:
    """rl-zoo3's ``env_wrapper`` / ``vec_env_wrapper`` value as a list (it may be one entry or none)."""
    value = hp.get(key)
    return value if isinstance(value, list) else [value] if value else []


def residual_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The residual set-up of a YAML block, ``{reference, scale[, clock]}`` (agent name, weight (-), clock (-)) or None: this
    script's ``residual`` key, or rl-zoo3's ``vec_env_wrapper`` naming :class:`agents.learning.residual.ResidualVecEnv`
    with its keyword arguments (the spelling ``python -m rl_zoo3.train --conf-file`` understands)."""
    if hp.get("residual"):
        residual = dict(hp["residual"])
    else:
        wrappers = _wrapper_entries(hp, "vec_env_wrapper")
        found = [w for w in wrappers if isinstance(w, dict) and RESIDUAL_WRAPPER in w]
        other = [
            w
            for w in wrappers
            if not (isinstance(w, dict) and RESIDUAL_WRAPPER in w)
            and _wrapper_name(w) not in (SHAPING_WRAPPER, SETTLE_WRAPPER, *TRAINING_WRAPPERS)
        ]
        if other:
            raise ValueError(
                f"vec_env_wrapper: only {', '.join((RESIDUAL_WRAPPER, SHAPING_WRAPPER, SETTLE_WRAPPER, *TRAINING_WRAPPERS))}"
                f" with their arguments are known, got {other}"
            )
        if not found:
            return None
        residual = dict(found[0][RESIDUAL_WRAPPER] or {})
    if not {"reference", "scale"} <= set(residual) <= {"reference", "scale", "clock"}:
        raise ValueError(
            f"residual: expected the keys reference, scale and optionally clock, got {residual!r}"
        )
    return residual


def _wrapper_name(entry: Any) -> str | None:
    """The class named by one entry of rl-zoo3's wrapper lists (a string, or a one-key mapping)."""
    if isinstance(entry, str):
        return entry
    if isinstance(entry, dict) and len(entry) == 1:
        return str(next(iter(entry)))
    return None


def shaping_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The progress shaping of a YAML block (the keyword arguments of
    :class:`agents.learning.progress_shaping.ProgressShapingVecEnv`, named in rl-zoo3's
    ``vec_env_wrapper``), or None. Its ``gamma`` defaults to the block's (the invariance needs it);
    another gamma than the block's is refused."""
    found = [w for w in _wrapper_entries(hp, "vec_env_wrapper") if _wrapper_name(w) == SHAPING_WRAPPER]
    if not found:
        return None
    if len(found) > 1:
        raise ValueError(f"vec_env_wrapper: {SHAPING_WRAPPER} given {len(found)} times")
    entry = found[0]
    kwargs = dict((entry.get(SHAPING_WRAPPER) or {}) if isinstance(entry, dict) else {})
    if not set(kwargs) <= {"gamma", "weight", "scale"}:
        raise ValueError(f"vec_env_wrapper: {SHAPING_WRAPPER} takes gamma, weight and scale, got {kwargs!r}")
    gamma = float(hp.get("gamma", 0.99))
    if "gamma" in kwargs and float(kwargs["gamma"]) != gamma:
        raise ValueError(
            f"vec_env_wrapper: the shaping's gamma {kwargs['gamma']} differs from the algorithm's {gamma}; "
            "potential-based shaping keeps the optimal policy only with the same discount"
        )
    return {**kwargs, "gamma": gamma}


def settle_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The settle-time reward of a YAML block (the keyword arguments of
    :class:`agents.learning.settle_reward.SettleTimeRewardVecEnv`, named in rl-zoo3's
    ``vec_env_wrapper``), or None. It replaces the training batch's reward, so it cannot be combined
    with the progress shaping of the env's reward."""
    found = [w for w in _wrapper_entries(hp, "vec_env_wrapper") if _wrapper_name(w) == SETTLE_WRAPPER]
    if not found:
        return None
    if len(found) > 1:
        raise ValueError(f"vec_env_wrapper: {SETTLE_WRAPPER} given {len(found)} times")
    if shaping_of(hp) is not None:
        raise ValueError(f"vec_env_wrapper: {SETTLE_WRAPPER} and {SHAPING_WRAPPER} cannot be combined")
    entry = found[0]
    kwargs = dict((entry.get(SETTLE_WRAPPER) or {}) if isinstance(entry, dict) else {})
    known = {"radius", "failure_penalty", "env_weight", "weight"}
    if not set(kwargs) <= known:
        raise ValueError(f"vec_env_wrapper: {SETTLE_WRAPPER} takes {sorted(known)}, got {kwargs!r}")
    return kwargs


def training_wrappers_of(hp: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(class name, keyword arguments) of the block's :data:`TRAINING_WRAPPERS` entries of
    ``vec_env_wrapper``, in their order (each at most once); ValueError for arguments that are not a mapping."""
    out: list[tuple[str, dict[str, Any]]] = []
    for entry in _wrapper_entries(hp, "vec_env_wrapper"):
        name = _wrapper_name(entry)
        if name not in TRAINING_WRAPPERS:
            continue
        if any(n == name for n, _ in out):
            raise ValueError(f"vec_env_wrapper: {name} given twice")
        kwargs = entry.get(name) if isinstance(entry, dict) else None
        if kwargs is not None and not isinstance(kwargs, dict):
            raise ValueError(f"vec_env_wrapper: {name}'s arguments must be a mapping, got {kwargs!r}")
        out.append((name, dict(kwargs or {})))
    return out


def import_name(name: str) -> Any:
    module, _, cls = name.rpartition(".")
    return getattr(importlib.import_module(module), cls)


def callbacks_of(hp: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(class name, keyword arguments) of each entry of rl-zoo3's ``callback`` key of a YAML block
    (one entry or a list; an entry is a name or a one-key mapping to its keyword arguments). Only the
    names of :data:`CALLBACKS` are known: ValueError for another."""
    out = []
    for entry in _wrapper_entries(hp, "callback"):
        name = _wrapper_name(entry)
        if name not in CALLBACKS:
            raise ValueError(f"callback: only {', '.join(CALLBACKS)} are known, got {entry!r}")
        kwargs = entry.get(name) if isinstance(entry, dict) else None
        if kwargs is not None and not isinstance(kwargs, dict):
            raise ValueError(f"callback: {name}'s arguments must be a mapping, got {kwargs!r}")
        out.append((name, dict(kwargs or {})))
    return out


def make_callbacks(entries: Sequence[tuple[str, dict[str, Any]]]) -> list[Any]:
    """The callbacks :func:`callbacks_of` named, built (a bad argument raises ValueError or TypeError)."""
    return [import_name(name)(**kwargs) for name, kwargs in entries]


def schedule_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The clock schedule of a YAML block, ``{reference, clock[, period][, paired]}`` (agent name,
    authority (-), control steps per decision, the reward paired with the reference's) or None:
    rl-zoo3's ``env_wrapper`` naming :class:`agents.learning.clock_schedule.ClockScheduleEnv` with its keyword
    arguments. A block cannot have both
    a schedule and a residual."""
    wrappers = _wrapper_entries(hp, "env_wrapper")
    found = [w for w in wrappers if isinstance(w, dict) and SCHEDULE_WRAPPER in w]
    if len(found) != len(wrappers):
        raise ValueError(f"env_wrapper: only {SCHEDULE_WRAPPER} with its arguments is known, got {wrappers}")
    if not found:
        return None
    schedule = dict(found[0][SCHEDULE_WRAPPER] or {})
    if not {"reference", "clock"} <= set(schedule) <= {"reference", "clock", "period", "paired"}:
        raise ValueError(
            f"env_wrapper: expected the keys reference, clock and optionally period and paired, got {schedule!r}"
        )
    if residual_of(hp):
        raise ValueError("env_wrapper: a clock schedule and a residual (vec_env_wrapper) cannot be combined")
    if hp.get("env_id", "CraneWindMixture-v0") != "CraneWindMixture-v0":
        raise ValueError(f"env_wrapper: a clock schedule trains on CraneWindMixture-v0, not {hp['env_id']!r}")
    return {"period": 0, **schedule}
