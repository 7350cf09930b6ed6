"""Controllers for CraneWind-v0 behind one interface (:class:`agents.base.Agent`).

>>> import agents
>>> agent = agents.load_agent("zvd")      # or "replay", "zv", "ppo", "sac", or a run folder of train.py
>>> agent.reset(); action = agent.act(obs, info)  # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path

from .base import Agent, check_action

__all__ = ["AGENT_NAMES", "MODELS_DIR", "Agent", "check_action", "load_agent"]

#: Where the shipped trained controllers live (one run folder per algorithm).
MODELS_DIR = Path(__file__).resolve().parent / "models"
#: Names :func:`load_agent` knows besides paths.
AGENT_NAMES = ("replay", "zv", "zvd", "direct_zv", "direct_zvd", "ppo", "sac")


def load_agent(name_or_path: str | Path) -> Agent:
    """An agent by name, or a trained model saved by ``train.py`` by path.

    * ``"replay"``: the paper's work cycle as actions, open loop;
    * ``"zv"``, ``"zvd"``: the same cycle, every joint command input-shaped for the current sway period;
    * ``"direct_zv"``, ``"direct_zvd"``: all joints straight to the target pose at once, shaped, then a
      slow joint trim (the classical reference motion);
    * ``"ppo"``, ``"sac"``: the trained controllers shipped in ``agents/models/``;
    * a path: a run folder of ``train.py`` or a model zip in it. Loading a model is loading code
      (pickles): only load files you trust.

    Raises:
        ValueError: for an unknown name that is not an existing path.
        FileNotFoundError: for a shipped model that is not there.
    """
    key = str(name_or_path)
    if key == "replay":
        from .replay import ReplayAgent

        return ReplayAgent()
    if key in ("zv", "zvd"):
        from .shaping import ShapedReplayAgent

        return ShapedReplayAgent(kind=key)
    if key in ("direct_zv", "direct_zvd"):
        from .direct import DirectShapedAgent

        return DirectShapedAgent(kind=key.split("_")[1])
    if key in ("ppo", "sac"):
        folder = MODELS_DIR / key
        if not folder.exists():
            raise FileNotFoundError(
                f"{key}: no shipped model in {folder} yet (train one with train.py --algo {key})"
            )
        return _trained(folder, key)
    path = Path(key)
    if not path.exists():
        raise ValueError(f"name_or_path: {key!r} is neither one of {AGENT_NAMES} nor an existing path")
    return _trained(path, None)


def _trained(path: Path, name: str | None) -> Agent:
    """A run of train.py: the policy alone, or reference + policy for a residual run."""
    import json

    from .sb3_agent import SB3Agent, resolve_model

    policy = SB3Agent(path, name=name)
    meta = resolve_model(path)[0].parent / "run.json"
    residual = json.loads(meta.read_text()).get("residual") if meta.exists() else None
    if not residual:
        return policy
    from .residual import ResidualAgent

    return ResidualAgent(
        load_agent(residual["reference"]),
        policy,
        residual["scale"],
        name=f"{policy.name} (residual on {residual['reference']})",
    )
