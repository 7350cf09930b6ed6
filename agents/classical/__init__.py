"""The classical controllers, and :func:`make`, which builds one by name.

* :mod:`.replay`: the paper's work cycle as actions, open loop;
* :mod:`.shaping`: the same cycle, input-shaped (ZV, ZVD) for the current sway period;
* :mod:`.direct`: all joints straight to the target pose at once, shaped, then a slow joint trim;
* :mod:`.lqr` and its linear model :mod:`.lqr_model`: the gain-scheduled LQR anti-sway controller.

They act on the observation alone and need no training extra; the learned controllers
(:mod:`agents.learning`) build their reference controllers here.
"""

from __future__ import annotations

from ..base import Agent
from .lqr import FAST_CLOCK, LQR_PRESETS

__all__ = ["CLASSICAL_NAMES", "FAST_CLOCK", "LQR_PRESETS", "make"]

#: The names :func:`make` knows.
CLASSICAL_NAMES = (
    "replay",
    "zv",
    "zvd",
    "direct_zv",
    "direct_zvd",
    "lqr",
    "lqr_pendulum",
    "lqr_fast",
    "classical",
)


def make(name: str, *, field: str = "name") -> Agent:
    """A new classical controller by name (see :func:`agents.load_agent` for what each one is).

    Raises:
        ValueError: for a name that is not one of :data:`CLASSICAL_NAMES`; the message starts with
            ``field`` (the caller's name for the argument, e.g. ``reference``).
    """
    # the other controllers are imported when asked for (the LQR is imported above for its presets)
    if name == "replay":
        from .replay import ReplayAgent

        return ReplayAgent()
    if name in ("zv", "zvd"):
        from .shaping import ShapedReplayAgent

        return ShapedReplayAgent(kind=name)
    if name in ("direct_zv", "direct_zvd"):
        from .direct import DirectShapedAgent

        return DirectShapedAgent(kind=name.split("_")[1])
    if name in ("lqr", "classical", "lqr_pendulum", "lqr_fast"):
        from .lqr import LQRAgent

        agent = LQRAgent(LQR_PRESETS["lqr" if name == "classical" else name])
        agent.name = name
        return agent
    raise ValueError(f"{field}: {name!r} is not one of the classical controllers {CLASSICAL_NAMES}")
