"""The agents by name: :func:`load_agent`, the entries it knows (:data:`REGISTRY`, each with its
:attr:`~AgentEntry.kind`) and the user's own agents (``module:Class``, ``path.py:Class``).

The registry sits just above the controllers: it imports the agent interface, the classical
controllers (:mod:`agents.classical`), the baselines (:mod:`agents.baselines`) and the learned
controllers' policy modules (:mod:`agents.learning.sb3_agent`, :mod:`~agents.learning.clock_schedule`,
:mod:`~agents.learning.residual`), never the benchmark or the training, which import it. The learned
controllers build their classical references with :func:`agents.classical.make`, not through here,
so no import comes back to the registry.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import re
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import classical
from .base import Agent
from .baselines import ZeroAgent
from .classical import FAST_CLOCK
from .learning.clock_schedule import ScheduledAgent
from .learning.sb3_agent import SB3Agent, resolve_model, run_meta

__all__ = [
    "AGENT_NAMES",
    "ALIASES",
    "FAST_CLOCK",
    "KINDS",
    "MODELS_DIR",
    "REGISTRY",
    "TRAINED_NAMES",
    "AgentEntry",
    "canonical_name",
    "kind_of",
    "load_agent",
    "load_class",
    "with_reference",
]

#: Where the shipped trained controllers live (one run folder per trained entry of :data:`REGISTRY`).
MODELS_DIR = Path(__file__).resolve().parent / "models"

#: What a leaderboard row can say an agent is.
KINDS = {
    "open-loop": "a fixed command sequence (shaped or not); no feedback on the load",
    "classical": "a classical closed-loop controller (feedback on the observation)",
    "residual": "a learned policy correcting a classical controller's commands at every step",
    "schedule": "a learned policy setting a classical controller's clock",
    "plain": "a learned policy alone, no classical controller under it",
    "distilled": "a small network trained to imitate another controller",
    "baseline": "no control at all (the floor)",
    "custom": "a user's agent (module:Class) that states no kind",
}


@dataclass(frozen=True)
class AgentEntry:
    """One name :func:`load_agent` knows.

    Attributes:
        name: the name (``--agents``, :func:`load_agent`).
        kind: what it is, one of :data:`KINDS` (the leaderboard's ``kind`` column).
        summary: one line for tables and ``--help``.
        model: the folder in :data:`MODELS_DIR` of a trained controller (a ``train.py`` run), or None.
        make: builds the agent, for anything that is not a shipped run folder.
    """

    name: str
    kind: str
    summary: str
    model: str | None = None
    make: Callable[[], Agent] | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind: {self.kind!r} is not one of {tuple(KINDS)}")
        if (self.model is None) == (self.make is None):
            raise ValueError(f"{self.name}: give exactly one of model and make")


def _classical(name: str, kind: str, summary: str) -> AgentEntry:
    return AgentEntry(name, kind, summary, make=functools.partial(classical.make, name))


#: Every name :func:`load_agent` knows, in the leaderboard's order. Adding an agent is one line here.
REGISTRY: dict[str, AgentEntry] = {
    e.name: e
    for e in (
        AgentEntry("zero", "baseline", "all commands 0: the crane stays where it starts", make=ZeroAgent),
        _classical("replay", "open-loop", "the paper's work cycle as actions"),
        _classical("zv", "open-loop", "the paper's cycle, every command ZV-shaped for the sway period"),
        _classical("zvd", "open-loop", "the paper's cycle, every command ZVD-shaped for the sway period"),
        _classical(
            "direct_zv", "classical", "all joints straight to the target, ZV-shaped, then a joint trim"
        ),
        _classical(
            "direct_zvd", "classical", "all joints straight to the target, ZVD-shaped, then a joint trim"
        ),
        _classical(
            "lqr",
            "classical",
            "gain-scheduled LQR on the double pendulum, integral action, wind feed-forward",
        ),
        _classical("lqr_pendulum", "classical", "the LQR designed on the slow pendulum mode alone"),
        _classical("lqr_fast", "classical", "lqr with its reference run 10 % fast (clock_rate 1.1)"),
        _classical("classical", "classical", "the best classical closed-loop controller (the LQR)"),
        AgentEntry(
            "ppo_residual", "residual", "PPO per-step residual on lqr_fast, every track", model="ppo_residual"
        ),
        AgentEntry(
            "sac_residual", "residual", "SAC per-step residual on lqr_fast, every track", model="sac_residual"
        ),
        AgentEntry(
            "ppo_plain",
            "plain",
            "plain PPO, no controller inside, trained on the paper track",
            model="ppo_plain",
        ),
        AgentEntry("mlp_distilled", "distilled", "an MLP policy imitating lqr_fast", model="mlp_distilled"),
    )
}
#: Old names kept for one release: each loads its new name with a DeprecationWarning.
ALIASES = {"ppo": "ppo_residual", "sac": "sac_residual"}
#: Names :func:`load_agent` knows besides paths and ``module:Class`` (the aliases not included).
AGENT_NAMES = tuple(REGISTRY)
#: The shipped trained controllers (a folder each in :data:`MODELS_DIR`).
TRAINED_NAMES = tuple(n for n, e in REGISTRY.items() if e.model is not None)

# module:Class or path/to/file.py:Class (the class name a Python identifier, so C:\ paths do not match)
_CLASS_SPEC = re.compile(r"^(?P<target>.+):(?P<attr>[A-Za-z_][A-Za-z0-9_]*)$")


def canonical_name(name: str) -> str:
    """``name`` with an old alias (:data:`ALIASES`) replaced by its new name, with a DeprecationWarning;
    any other spec unchanged."""
    if name in ALIASES:
        new = ALIASES[name]
        warnings.warn(
            f"agent {name!r} is now called {new!r}; the old name goes in the next release",
            DeprecationWarning,
            stacklevel=3,
        )
        return new
    return name


def load_agent(name_or_path: str | Path) -> Agent:
    """An agent by name (:data:`REGISTRY`), a trained model by path, or the user's own class.

    * ``"zero"``: all commands 0 (the baseline);
    * ``"replay"``: the paper's work cycle as actions, open loop;
    * ``"zv"``, ``"zvd"``: the same cycle, every joint command input-shaped for the current sway period;
    * ``"direct_zv"``, ``"direct_zvd"``: all joints straight to the target pose at once, shaped, then a
      slow joint trim (the classical reference motion);
    * ``"lqr"``: closed-loop, gain-scheduled LQR anti-sway control with integral action, wind
      feed-forward and (noisy track) a Kalman filter under two headings of the box, on a ZV-shaped
      time-optimal reference, designed on the rope-and-box double pendulum (:mod:`agents.classical.lqr`);
      ``"lqr_pendulum"``: the same designed on the slow pendulum mode alone; ``"lqr_fast"``: ``lqr``
      with its reference run 10 % fast (``clock_rate`` 1.1, chosen on selection seeds: the reference
      of the residuals); ``"classical"``: the best classical closed-loop controller, chosen on
      selection seeds (the LQR);
    * ``"ppo_residual"``, ``"sac_residual"``: the trained generalists shipped in ``agents/models/``
      (one model for all four tracks): per-step residuals on the compiled ``lqr_fast``, whose policy
      at every control step corrects the LQR's joint commands (0.1 × its first four entries) and sets
      the LQR's clock (``1.1 + 0.3·a₅``), trained on minus the settle time
      (:mod:`agents.learning.residual`, :mod:`agents.learning.settle_reward`). ``"ppo"`` and
      ``"sac"`` are their old names, kept for one release (a DeprecationWarning);
    * ``"ppo_plain"``: a PPO policy alone, with no reference controller, trained from scratch on the
      paper track with training-only aids (``agents/learning/hyperparams/ppo_plain.yml``);
      ``"mlp_distilled"``: an SB3 MLP policy trained by imitation of ``lqr_fast``
      (:mod:`agents.learning.distill`), the plain pipeline's reference;
    * a path: a run folder of ``train.py``, a model zip in it, or an rl-zoo3 log folder such as
      ``logs/ppo/CraneWind-v0_1`` (a residual or scheduled run comes back as reference + policy,
      :func:`with_reference`);
    * ``"module:Class"`` or ``"path/to/file.py:Class"``: your own agent (:func:`load_class`).

    Security: loading a trained model is loading code. Its zip and its VecNormalize ``.pkl`` are
    unpickled, and a pickle can run anything; load only files you trust (the shipped models, your own
    runs), never a model downloaded from an unknown source. ``module:Class`` imports and runs that
    module.

    A run is refused rather than loaded wrong: every error below names the file and what is wrong.

    Raises:
        ValueError: for an unknown name that is not an existing path or a ``module:Class``; for a
            ``run.json`` that is not valid JSON or names no known algorithm; a model zip of another
            algorithm than ``run.json`` names, or one that does not load (truncated); a VecNormalize
            file that does not unpickle; a ``module:Class`` that does not import or is no agent.
        FileNotFoundError: for a shipped model that is not there; for a run whose ``run.json`` records
            observation normalisation but whose VecNormalize file is missing.
    """
    key = canonical_name(str(name_or_path))
    entry = REGISTRY.get(key)
    if entry is not None:
        if entry.make is not None:
            return entry.make()
        folder = MODELS_DIR / str(entry.model)
        if not folder.exists():
            raise FileNotFoundError(
                f"{key}: no shipped model in {folder} yet (train one with train.py and agents.learning.select_checkpoint)"
            )
        return _trained(folder, key)
    path = Path(key)
    if path.exists():
        return _trained(path, None)
    if _CLASS_SPEC.match(key):
        return load_class(key)
    raise ValueError(
        f"name_or_path: {key!r} is neither one of {AGENT_NAMES}, an existing path, nor module:Class"
    )


def _import_target(target: str, spec: str) -> Any:
    """The module ``target`` names: a ``.py`` file (by path) or an importable module."""
    if target.endswith(".py"):
        file = Path(target).resolve()
        if not file.is_file():
            raise ValueError(f"{spec}: no such file: {target}")
        module_name = f"_crane_wind_user_{file.stem}_{abs(hash(str(file))):x}"
        if module_name in sys.modules:
            return sys.modules[module_name]
        module_spec = importlib.util.spec_from_file_location(module_name, file)
        if module_spec is None or module_spec.loader is None:
            raise ValueError(f"{spec}: cannot import {target} as Python")
        module = importlib.util.module_from_spec(module_spec)
        sys.modules[module_name] = module  # before it runs: dataclasses and pickle look it up
        try:
            module_spec.loader.exec_module(module)
        except Exception as err:
            del sys.modules[module_name]
            raise ValueError(f"{spec}: importing {target} failed: {type(err).__name__}: {err}") from err
        return module
    try:
        return importlib.import_module(target)
    except ModuleNotFoundError as err:
        raise ValueError(f"{spec}: no module named {err.name!r} (is it on sys.path?)") from err
    except Exception as err:
        raise ValueError(f"{spec}: importing {target} failed: {type(err).__name__}: {err}") from err


def _class_of(spec: str) -> Any:
    match = _CLASS_SPEC.match(spec)
    if match is None:
        raise ValueError(f"{spec}: expected module:Class or path/to/file.py:Class")
    module = _import_target(match["target"], spec)
    try:
        return getattr(module, match["attr"])
    except AttributeError:
        raise ValueError(f"{spec}: {match['target']} has no {match['attr']!r}") from None


def load_class(spec: str) -> Agent:
    """Your own agent: ``"module:Class"`` (an importable module, e.g. from the current directory) or
    ``"path/to/file.py:Class"``, called with no arguments. The result must have the :class:`Agent`
    methods ``reset()`` and ``act(obs, info)``; a class attribute ``kind`` (one of :data:`KINDS`)
    says what it is on the leaderboard (default ``"custom"``).

    Raises:
        ValueError: naming ``spec``, for a module that does not import, a missing attribute, a class
            that cannot be built with no arguments, or an object without ``reset`` and ``act``.
    """
    factory = _class_of(spec)
    if not callable(factory):
        raise ValueError(f"{spec}: is a {type(factory).__name__}, not a class")
    try:
        agent = factory()
    except Exception as err:
        raise ValueError(f"{spec}: calling it with no arguments failed: {type(err).__name__}: {err}") from err
    missing = [m for m in ("reset", "act") if not callable(getattr(agent, m, None))]
    if missing:
        raise ValueError(f"{spec}: its object has no {' or '.join(missing)}() (see agents.Agent)")
    return agent  # type: ignore[no-any-return]


def kind_of(name_or_path: str | Path) -> str:
    """What the agent ``name_or_path`` names is (one of :data:`KINDS`), without building it: the
    registry entry's kind; a trained run's by its ``run.json`` (``residual``, ``schedule``, a ``kind``
    it records, else ``plain``); a ``module:Class``'s class attribute ``kind`` (else ``custom``)."""
    key = str(name_or_path)
    key = ALIASES.get(key, key)
    if key in REGISTRY:
        return REGISTRY[key].kind
    path = Path(key)
    if path.exists():
        meta = run_meta(resolve_model(path)[0])
        if meta.get("kind") in KINDS:
            return str(meta["kind"])
        return "schedule" if meta.get("schedule") else "residual" if meta.get("residual") else "plain"
    kind = getattr(_class_of(key), "kind", "custom")
    return kind if kind in KINDS else "custom"


def _trained(path: Path, name: str | None) -> Agent:
    """A trained run: the policy alone, or reference + policy for a residual or scheduled run."""
    policy = SB3Agent(path, name=name)
    return with_reference(policy, run_meta(resolve_model(path)[0]), policy.name)


def with_reference(policy: Agent, meta: dict, name: str) -> Agent:
    """The agent a trained policy stands for, by its run's ``run.json`` (``meta``): the policy itself;
    a :class:`~agents.learning.residual.ResidualAgent` (``residual``: reference + scaled correction); or a
    :class:`~agents.learning.clock_schedule.ScheduledAgent` (``schedule``: the policy sets the reference's clock)."""
    residual, schedule = meta.get("residual"), meta.get("schedule")
    if schedule:
        return ScheduledAgent(
            classical.make(schedule["reference"], field="reference"),
            policy,
            schedule["clock"],
            schedule.get("period", 0),
            name=f"{name} (clock schedule of {schedule['reference']})",
        )
    if residual:
        # imported here: the residual's training wrapper needs stable-baselines3 (the train extra's torch)
        from .learning.residual import ResidualAgent

        return ResidualAgent(
            classical.make(residual["reference"], field="reference"),
            policy,
            residual["scale"],
            name=f"{name} (residual on {residual['reference']})",
            clock=residual.get("clock", 0.0),
        )
    return policy
