"""The native vector twin of CraneWind-v0: N environments stepped by one numba call.

Sub-environment ``i`` behaves bitwise like a :class:`~crane_env.envs.CraneWindEnv` reset with seed
``seed + i`` (or ``seeds[i]``) and reset without a seed whenever its episode ends: both draw their
episodes with :func:`~crane_env.envs.episode.draw_episode` from their own generator and step the same
compiled :func:`~crane_env.envs.task.step_one`.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import numba
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..rendering import CraneRenderer
from . import contract, task
from .crane_wind import CraneWindEnv, observation_space_for, render_frame
from .episode import EnvOptions, Episode, check_seed, draw_episode

__all__ = [
    "PARALLEL_THRESHOLD",
    "AdaptiveStep",
    "CraneWindVectorEnv",
    "ThreadedStep",
    "batch_stepper",
    "check_num_threads",
]

#: Only batches at least this large are ever stepped on numba's thread pool (smaller ones stay
#: serial: the pool's start-up costs more than it saves there).
PARALLEL_THRESHOLD = 64


def check_num_threads(num_threads: Any) -> int | None:
    """``num_threads`` as None (measured, :class:`AdaptiveStep`) or an int in [1, numba's
    ``NUMBA_NUM_THREADS``], or a ValueError naming it."""
    limit = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    if num_threads is None:
        return None
    if isinstance(num_threads, (bool, np.bool_)) or not isinstance(num_threads, (int, np.integer)):
        raise ValueError(f"num_threads: expected None or an integer in [1, {limit}], got {num_threads!r}")
    if not 1 <= num_threads <= limit:
        raise ValueError(
            f"num_threads: expected None or an integer in [1, {limit}] (numba's NUMBA_NUM_THREADS), "
            f"got {num_threads}"
        )
    return int(num_threads)


class ThreadedStep:
    """:func:`~.task.step_batch_parallel` on ``num_threads`` of numba's threads (numba's own setting
    is restored after each call; picklable, unlike a closure)."""

    def __init__(self, num_threads: int) -> None:
        self.num_threads = num_threads

    def __call__(self, *arrays: np.ndarray) -> None:
        before = numba.get_num_threads()
        numba.set_num_threads(self.num_threads)
        try:
            task.step_batch_parallel(*arrays)
        finally:
            numba.set_num_threads(before)


def _median(times: deque[float]) -> float:
    return sorted(times)[len(times) // 2]


class AdaptiveStep:
    """Steps with whichever of ``candidates`` (kernel calls with the same arguments and bitwise the
    same results: serial, threaded) has lately taken the least wall time a call.

    Threads pay on idle cores and lose many times over when the cores are shared (another process
    spinning beside them, training's torch, parallel tests), and which holds can change during a run.
    So the chosen candidate is timed on every call and the other one is tried now and then: after
    ``MIN_INTERVAL`` calls, then, each time it loses again, twice as long after, up to
    ``MAX_INTERVAL`` calls (one losing try in 256 costs a few per cent). A try whose median over the
    last three beats the median of the chosen one's last ``KEEP`` calls takes over. When the chosen
    one's median moves by more than a factor of two (less is the noise of shared cores), the machine
    has changed: the other's tries are forgotten and it is tried again soon. ``clock`` is injectable
    for tests. Measured with ``benchmarks/bench_vector_threads.py``.
    """

    MIN_INTERVAL = 16
    MAX_INTERVAL = 256
    KEEP = 9

    def __init__(self, candidates: Sequence[Any], clock: Any = time.perf_counter) -> None:
        if len(candidates) != 2:
            raise ValueError(f"candidates: expected two kernel calls, got {len(candidates)}")
        self.candidates = tuple(candidates)
        self.clock = clock
        #: Index of the candidate in use (0: the first, serial).
        self.chosen = 0
        #: Calls made with each candidate, tries included.
        self.calls = [0, 0]
        self._record: deque[float] = deque(maxlen=self.KEEP)  # the chosen one's last calls (s)
        self._tries: deque[float] = deque(maxlen=3)  # the other one's last tries (s)
        self._reference = math.inf  # the chosen one's median when the other was last tried (s)
        self._interval = self.MIN_INTERVAL
        self._countdown = self.MIN_INTERVAL

    def __call__(self, *arrays: np.ndarray) -> None:
        self._countdown -= 1
        trying = self._countdown <= 0 and len(self._record) > 0
        k = 1 - self.chosen if trying else self.chosen
        t0 = self.clock()
        self.candidates[k](*arrays)
        dt = self.clock() - t0
        self.calls[k] += 1
        if not trying:
            self._record.append(dt)
            if len(self._record) >= self.KEEP // 2 + 1 and self._reference < math.inf:
                m = _median(self._record)
                if not 0.5 * self._reference <= m <= 2.0 * self._reference:
                    self._tries.clear()
                    self._reference = m
                    self._interval = self.MIN_INTERVAL
                    self._countdown = min(self._countdown, self.MIN_INTERVAL)
            return
        self._tries.append(dt)
        if _median(self._tries) < _median(self._record):
            self.chosen = k  # the other one is faster now; the loser's latest calls are its tries
            self._record, self._tries = deque(self._tries, self.KEEP), deque(list(self._record)[-3:], 3)
            self._interval = self.MIN_INTERVAL
        else:
            self._interval = min(2 * self._interval, self.MAX_INTERVAL)
        self._reference = _median(self._record)
        self._countdown = self._interval


def batch_stepper(num_envs: int, num_threads: int | None) -> Any:
    """The kernel call that steps a batch (a single track's or the mixture's: the same driver):
    :func:`~.task.step_batch`, a :class:`ThreadedStep` of ``num_threads`` threads or, for None, an
    :class:`AdaptiveStep` between the two on all of numba's threads. Batches below
    :data:`PARALLEL_THRESHOLD` and a numba limited to one thread are always serial. Every choice
    gives bitwise the same results: the environments are independent."""
    limit = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    if num_threads == 1 or num_envs < PARALLEL_THRESHOLD or limit == 1:
        return task.step_batch
    if num_threads is None:
        return AdaptiveStep((task.step_batch, ThreadedStep(limit)))
    return ThreadedStep(num_threads)


class CraneWindVectorEnv(VectorEnv):
    """``num_envs`` CraneWind-v0 environments in flat arrays (``gymnasium.make_vec("CraneWind-v0", N)``).

    Args:
        num_envs: number of sub-environments.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default: the step after an episode
            ends resets that sub-environment and ignores its action) or ``AutoresetMode.SAME_STEP`` (it
            is reset in the same step; as in Gymnasium's own vector envs, the top-level info is the
            reset's and the step's own observation and info are in ``infos["final_obs"]`` and
            ``infos["final_info"]``, masked by ``_final_obs`` / ``_final_info``).
        render_mode: ``"rgb_array"`` renders every sub-environment (a tuple of frames).
        num_threads: numba threads a step uses. None (the default): measured. Threads pay on idle
            cores, but on shared ones (training beside torch, tests beside other jobs) they wait on
            each other and a step gets many times slower than serial; so the env times its serial
            and its threaded step as it goes and uses whichever is faster (:class:`AdaptiveStep`).
            1: always serial; k > 1: always k threads. At most numba's ``NUMBA_NUM_THREADS``;
            batches below :data:`PARALLEL_THRESHOLD` are always serial. The results are bitwise the
            same for every value.
        **kwargs: the keyword arguments of :class:`~crane_env.envs.CraneWindEnv`.

    ``infos`` holds arrays over the sub-environments for every key of the single environment's info
    (``reward_terms`` as a dict of arrays, ``failure`` as an object array of names or None), each
    with its ``_key`` mask.
    """

    # gymnasium declares metadata as a plain attribute, not a ClassVar
    metadata = {  # noqa: RUF012
        "render_modes": ["rgb_array"],
        "render_fps": CraneWindEnv.metadata["render_fps"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        num_threads: int | None = None,
        **kwargs: Any,
    ) -> None:
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        #: The numba threads a step uses (None measures and picks serial or all of numba's; 1 is serial).
        self.num_threads = check_num_threads(num_threads)
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode: expected NEXT_STEP or SAME_STEP, got {autoreset_mode!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected 'rgb_array' or None, got {render_mode!r}")
        self.options = EnvOptions.create(**kwargs)
        #: One name per entry of a sub-environment's observation (as the single env's).
        self.observation_names: tuple[str, ...] = self.options.observation_names
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.single_observation_space = observation_space_for(self.options)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

        n, o = self.num_envs, self.options
        # the config table of the episodes' tracks, one row here, and each sub-environment's row in it
        self._config = o.config_array()[None, :]
        self._track_of = np.zeros(n, dtype=np.int64)
        self._states = np.zeros((n, task.STATE_LEN))
        self._episodes_arr = np.zeros((n, task.EPISODE_LEN))
        self._streams = np.zeros((n, task.N_STREAMS), dtype=np.uint64)
        self._obs = np.zeros((n, o.observation_size), dtype=np.float32)
        self._infos = np.zeros((n, task.INFO_LEN))
        self._scratch = np.zeros((n, task.SCRATCH_LEN))
        self._rewards = np.zeros(n)
        self._codes = np.zeros(n, dtype=np.int64)
        self._actions = np.zeros((n, 4))
        self._needs_reset = np.zeros(n, dtype=bool)
        self._episodes: list[Episode | None] = [None] * n
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._renderers: list[Any] = []
        self._step_batch = batch_stepper(n, self.num_threads)
        #: Optional hook, None by default: called with a sub-environment's index at each of its
        #: autoresets, it returns the EnvOptions (or None: :attr:`options`) that sub-environment's next
        #: episode is drawn with (the mixture batch calls it once the track is drawn, which
        #: ``tracks`` then names; None: that track's options). A training-only curriculum sets it
        #: (:class:`agents.learning.start_curriculum.StartCurriculum`); ``reset()`` never calls it.
        self.autoreset_options: Callable[[int], EnvOptions | None] | None = None

    # --- resets --------------------------------------------------------------------------------
    def _reset_many(self, indices: np.ndarray, options: Sequence[Any] | None = None) -> None:
        """Draw new episodes for the sub-environments ``indices`` (each from its own generator, with
        its already validated options) and start them with one kernel call. An invalid initial state
        (a strong updraft can slacken the rope at t = 0) is not an error: that sub-environment's info
        names the failure and its first step ends the episode with it."""
        hook = self.autoreset_options if options is None else None
        for j, i in enumerate(indices):
            rng = self._rngs[i]
            if rng is None:
                rng, _ = seeding.np_random(None)
                self._rngs[i] = rng
            if options is not None:
                episode_options = options[j]
            else:
                episode_options = (hook(int(i)) if hook is not None else None) or self.options
            self._start_episode(i, draw_episode(rng, episode_options))
        self._start(indices)

    def _start_episode(self, i: int, ep: Episode) -> None:
        """Load the drawn episode ``ep`` into sub-environment ``i``'s arrays."""
        self._episodes[i] = ep
        self._states[i] = ep.state
        self._episodes_arr[i] = ep.episode
        self._streams[i] = ep.streams

    def _start(self, indices: np.ndarray) -> None:
        """Observation and info at the start of the episodes of ``indices`` (one kernel call)."""
        codes = np.zeros(len(indices), dtype=np.int64)
        task.reset_batch(
            np.asarray(indices, dtype=np.int64),
            self._states,
            self._episodes_arr,
            self._streams,
            self._config,
            self._track_of,
            self._obs,
            self._infos,
            self._scratch,
            codes,
        )

    def _reset_arguments(
        self,
        seed: int | Sequence[int | None] | None,
        options: dict[str, Any] | Sequence[dict[str, Any] | None] | None,
    ) -> tuple[list[int | None], list[dict[str, Any] | None]]:
        """``reset``'s seeds and options, one of each per sub-environment, validated (ValueError)."""
        if options is None or isinstance(options, dict):
            per_env = [options] * self.num_envs
        else:
            per_env = list(options)
            if len(per_env) != self.num_envs:
                raise ValueError(f"options: expected {self.num_envs} option dicts, got {len(per_env)}")
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (bool, np.bool_, str, bytes, dict)):
            # True is an int to Python, not a seed (the single env refuses it too)
            raise ValueError(f"seed: expected None, an integer >= 0 or one per sub-environment, got {seed!r}")
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            try:
                seeds = list(seed)
            except TypeError:  # 1.5, an object: not a seed nor a sequence of them
                raise ValueError(
                    f"seed: expected None, an integer >= 0 or one per sub-environment, got {seed!r}"
                ) from None
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
        return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)], per_env

    def _episode_options(self, per_env: list[dict[str, Any] | None]) -> list[Any]:
        """Each sub-environment's episode options for ``reset``'s ``options`` (ValueError if invalid)."""
        return [self.options.with_reset_options(o) for o in per_env]

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | Sequence[dict[str, Any] | None] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all sub-environments; ``seed`` (int: ``seed + i``, or one per sub-environment) reseeds
        their generators; ``options`` (see :class:`CraneWindEnv`) applies to every one, or give one per
        sub-environment. Everything is validated before any sub-environment changes."""
        seeds, per_env = self._reset_arguments(seed, options)
        episode_options = self._episode_options(per_env)
        rngs = [
            seeding.np_random(s)[0] if s is not None or self._rngs[i] is None else None
            for i, s in enumerate(seeds)
        ]
        # nothing has changed so far; from here on nothing can fail on the caller's input
        for i, rng in enumerate(rngs):
            if rng is not None:
                self._rngs[i] = rng
        self._fresh_buffers()
        self._reset_many(np.arange(self.num_envs), episode_options)
        self._needs_reset[:] = False
        return self._obs, self._batch_info(np.ones(self.num_envs, dtype=bool))

    def _fresh_buffers(self) -> None:
        """New output arrays for the kernel to fill: what a step returns is then the user's to keep,
        with no copies (every entry is rewritten by each step and each reset)."""
        self._obs = np.empty_like(self._obs)
        self._infos = np.empty_like(self._infos)
        self._rewards = np.empty_like(self._rewards)

    # --- steps ---------------------------------------------------------------------------------
    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.num_envs, 4):
            raise ValueError(f"actions: expected shape ({self.num_envs}, 4), got {actions.shape}")
        if not np.all(np.isfinite(actions)):
            raise ValueError("actions: must be finite")
        if self._episodes[0] is None:  # reset() fills all of them at once
            raise RuntimeError("call reset() first")
        self._actions[:] = actions
        resetting = self._needs_reset.copy()
        self._fresh_buffers()
        self._step_batch(
            self._states,
            self._episodes_arr,
            self._streams,
            self._config,
            self._track_of,
            self._actions,
            self._obs,
            self._infos,
            self._scratch,
            self._rewards,
            self._codes,
        )
        terminated = self._codes != 0
        truncated = ~terminated & (self._states[:, task.S_STEP] >= self.options.max_episode_steps)
        rewards = self._rewards
        done = terminated | truncated
        if self.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP:
            # sub-environments that ended last step start afresh now; their action is ignored
            if resetting.any():
                self._reset_many(np.flatnonzero(resetting))
            rewards[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
            self._needs_reset = done & ~resetting
            infos = self._batch_info(np.ones(self.num_envs, dtype=bool))
            return self._obs, rewards, terminated, truncated, infos
        # SAME_STEP, as Gymnasium's own vector envs do it: a finished sub-environment is reset at once;
        # its final observation and the step's info go to "final_obs" and "final_info", and the
        # top-level info is the reset's, matching the observation returned
        if done.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = self._obs[i].copy()
            final_info = self._batch_info(done.copy(), copy=True)
            self._reset_many(np.flatnonzero(done))
            infos = self._batch_info(np.ones(self.num_envs, dtype=bool))
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
        else:
            infos = self._batch_info(np.ones(self.num_envs, dtype=bool))
        return self._obs, rewards, terminated, truncated, infos

    def _batch_info(self, mask: np.ndarray, copy: bool = False) -> dict[str, Any]:
        # the buffer is fresh every step (_fresh_buffers), so the dict may view it unless rows of it
        # are rewritten by resets still to come in this step
        return contract.info_dict(self._infos, mask, copy=copy)

    # --- access for adapters and users ---------------------------------------------------------
    def episode(self, i: int) -> Episode:
        """What sub-environment ``i``'s last reset drew."""
        ep = self._episodes[i]
        if ep is None:
            raise RuntimeError("call reset() first")
        return ep

    # gymnasium annotates render() with an unbound type variable; this one returns RGB frames
    def render(self) -> tuple[np.ndarray, ...] | None:  # type: ignore[override]
        if self.render_mode is None:
            return None
        if not self._renderers:
            crane = self.options.crane_params
            self._renderers = [
                CraneRenderer(render_mode="rgb_array", crane=crane) for _ in range(self.num_envs)
            ]
        return tuple(
            r.render(render_frame(self._infos[i], self.episode(i), self.options))
            for i, r in enumerate(self._renderers)
        )

    def close_extras(self, **kwargs: Any) -> None:
        for r in getattr(self, "_renderers", []):  # also when __init__ raised before setting it
            r.close()
        self._renderers = []

    # as the single env: the renderers (pygame fonts and surfaces) are left behind by pickling and
    # deep copies, and rebuilt by the copy's first render()
    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderers"] = []
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
