"""The agents by name: :func:`load_agent` and what it knows (:data:`AGENT_NAMES`).

The registry sits just above the controllers: it imports the agent interface, the classical
controllers (:mod:`agents.classical`) and the learned controllers' policy modules
(:mod:`agents.learning.sb3_agent`, :mod:`~agents.learning.clock_schedule`,
:mod:`~agents.learning.residual`), never the benchmark or the training, which import it. The learned
controllers build their classical references with :func:`agents.classical.make`, not through here,
so no import comes back to the registry.
"""

from __future__ import annotations

from pathlib import Path

from . import classical
from .base import Agent
from .classical import CLASSICAL_NAMES, FAST_CLOCK
from .learning.clock_schedule import ScheduledAgent
from .learning.sb3_agent import SB3Agent, read_run_json, resolve_model, run_json_of

__all__ = ["AGENT_NAMES", "FAST_CLOCK", "MODELS_DIR", "TRAINED_NAMES", "load_agent", "with_reference"]

#: Where the shipped trained controllers live (one run folder per algorithm).
MODELS_DIR = Path(__file__).resolve().parent / "models"
#: Names :func:`load_agent` knows besides paths.
AGENT_NAMES = (*CLASSICAL_NAMES, "ppo", "sac", "ppo_plain")
#: The shipped trained controllers (a folder each in :data:`MODELS_DIR`).
TRAINED_NAMES = ("ppo", "sac", "ppo_plain")


def load_agent(name_or_path: str | Path) -> Agent:
    """An agent by name, or a trained model saved by ``train.py`` by path.

    * ``"zero"``: zero commands (the crane does nothing), the baseline;
    * ``"replay"``: the paper's work cycle as actions, open loop;
    * ``"zv"``, ``"zvd"``: the same cycle, every joint command input-shaped for the current sway period;
    * ``"direct_zv"``, ``"direct_zvd"``: all joints straight to the target pose at once, shaped, then a
      slow joint trim (the classical reference motion);
    * ``"lqr"``: closed-loop, gain-scheduled LQR anti-sway control with integral action, wind
      feed-forward and (noisy track) a Kalman filter under two headings of the box, on a ZV-shaped
      time-optimal reference, designed on the rope-and-box double pendulum (:mod:`agents.classical.lqr`);
      ``"lqr_pendulum"``: the same designed on the slow pendulum mode alone (the LQR before
      2026-12-16); ``"lqr_fast"``: ``lqr`` with its reference run 10 % fast (``clock_rate`` 1.1,
      chosen on selection seeds: the reference of the residuals ``ppo`` and ``sac``);
      ``"classical"``: the best classical closed-loop controller, chosen on selection seeds (the LQR);
    * ``"ppo"``, ``"sac"``: the trained generalists shipped in ``agents/models/`` (one model for all
      four tracks): per-step residuals on the compiled ``lqr_fast``, whose policy at every control
      step corrects the LQR's joint commands (0.1 × its first four entries) and sets the LQR's clock
      (``1.1 + 0.3·a₅``), trained on minus the settle time (:mod:`agents.learning.residual`,
      :mod:`agents.learning.settle_reward`); ``"ppo_plain"``: a policy alone, with no reference
      controller, shipped for comparison;
    * a path: a run folder of ``train.py`` or a model zip in it (a residual or scheduled run comes back
      as reference + policy, :func:`with_reference`).

    Security: loading a trained model is loading code. Its zip and its VecNormalize ``.pkl`` are
    unpickled, and a pickle can run anything; load only files you trust (the shipped models, your own
    runs), never a model downloaded from an unknown source.

    A run is refused rather than loaded wrong: every error below names the file and what is wrong.

    Raises:
        ValueError: for an unknown name that is not an existing path; for a ``run.json`` that is not
            valid JSON or names no known algorithm; a model zip of another algorithm than ``run.json``
            names, or one that does not load (truncated); a VecNormalize file that does not unpickle.
        FileNotFoundError: for a shipped model that is not there; for a run whose ``run.json`` records
            observation normalisation but whose VecNormalize file is missing.
    """
    key = str(name_or_path)
    if key in CLASSICAL_NAMES:
        return classical.make(key)
    if key in TRAINED_NAMES:
        folder = MODELS_DIR / key
        if not folder.exists():
            raise FileNotFoundError(
                f"{key}: no shipped model in {folder} yet (train one with train.py and agents.learning.select_checkpoint)"
            )
        return _trained(folder, key)
    path = Path(key)
    if not path.exists():
        raise ValueError(f"name_or_path: {key!r} is neither one of {AGENT_NAMES} nor an existing path")
    return _trained(path, None)


def _trained(path: Path, name: str | None) -> Agent:
    """A run of train.py: the policy alone, or reference + policy for a residual or scheduled run."""
    policy = SB3Agent(path, name=name)
    meta = run_json_of(resolve_model(path)[0])
    return with_reference(policy, read_run_json(meta) if meta is not None else {}, policy.name)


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
