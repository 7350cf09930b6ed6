"""A training run's folder on disk: every file written all or nothing, checkpoints with the run's
identity beside them, the evaluation history, and the checks ``train.py`` makes on a folder before
any work (a fresh run refuses another run's files; ``--resume`` continues only its own).

A run folder holds: best_model.zip + best_model_vecnormalize.pkl (chosen by evaluation),
final_model.zip + vecnormalize.pkl, checkpoints/, evaluations.npz, tb/ (TensorBoard), run.json.

Every file of a run is written all or nothing (a temporary file renamed over the old one), so a crash or
Ctrl-C mid-save leaves the previous file, never a truncated one. ``--resume`` continues from the newest
checkpoint whose model, VecNormalize statistics and (SAC) replay buffer all load, saying which newer ones
it skipped and why, and it keeps the evaluation history and the best mean reward, so ``evaluations.npz``
grows and ``best_model.zip`` is replaced only by a better model. A run folder has an identity
(``run.json``'s ``run_id``, repeated beside every checkpoint): a fresh run refuses an ``--out`` holding
another run's files, and ``--resume`` continues only its own run's checkpoints.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import uuid
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import VecNormalize

__all__ = [
    "RUN_FILES",
    "RUN_ID_SUFFIX",
    "TMP_SUFFIX",
    "atomic_save",
    "check_evaluations",
    "check_out",
    "check_run_folder",
    "checkpoint_run_id",
    "checkpoints",
    "earlier_wall_time",
    "latest_checkpoint",
    "load_checkpoint",
    "make_out",
    "pickle_to",
    "read_evaluations",
    "run_files",
    "run_id_of",
    "save_checkpoint",
    "write_text",
]


#: What a partly written file is called while it is written (see :func:`atomic_save`).
TMP_SUFFIX = ".tmp"


def atomic_save(path: Path, save: Callable[[str], object]) -> None:
    """Write ``path`` all or nothing: ``save(tmp)`` writes a temporary file beside it (``<name>.tmp``),
    which is flushed to disk and renamed over ``path`` (os.replace: atomic on POSIX). A crash, SIGKILL or
    Ctrl-C mid-save leaves the previous ``path`` (or none) and at most a stray ``.tmp``, never a
    truncated ``path``."""
    path = Path(path)
    tmp = path.with_name(path.name + TMP_SUFFIX)
    try:
        save(str(tmp))
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_text(path: Path, text: str) -> None:
    atomic_save(path, lambda tmp: Path(tmp).write_text(text))


def pickle_to(obj: object) -> Callable[[str], None]:
    """A ``save`` for :func:`atomic_save` that pickles ``obj`` (what VecNormalize.save does)."""

    def save(tmp: str) -> None:
        with open(tmp, "wb") as f:
            pickle.dump(obj, f)

    return save


def save_checkpoint(model: Any, folder: Path, run_id: str | None = None) -> Path:
    """Save the checkpoint of ``model`` at its step count into ``folder``, each file atomically: the
    run's id (``run_id``, if given: ``--resume`` continues only its own run's checkpoints), the replay
    buffer (SAC) and the VecNormalize statistics first, the model zip last, so a model zip stands for a
    complete checkpoint. Returns the model zip's path."""
    steps = model.num_timesteps
    if run_id is not None:
        write_text(folder / f"rl_model_{steps}_steps{RUN_ID_SUFFIX}", run_id)
    if getattr(model, "replay_buffer", None) is not None:
        atomic_save(folder / f"rl_model_replay_buffer_{steps}_steps.pkl", model.save_replay_buffer)
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        atomic_save(folder / f"rl_model_vecnormalize_{steps}_steps.pkl", pickle_to(vecnorm))
    path = folder / f"rl_model_{steps}_steps.zip"
    atomic_save(path, model.save)
    return path


def checkpoints(folder: Path) -> list[tuple[Path, Path | None, Path | None]]:
    """(model, vecnormalize, replay buffer) of every checkpoint in ``folder``, newest first; a file that
    does not exist is None."""
    found = []
    for model in folder.glob("rl_model_*_steps.zip"):
        try:
            steps = int(model.stem.split("_")[-2])
        except ValueError:
            continue
        stats = folder / f"rl_model_vecnormalize_{steps}_steps.pkl"
        buffer = folder / f"rl_model_replay_buffer_{steps}_steps.pkl"
        found.append((steps, model, stats if stats.exists() else None, buffer if buffer.exists() else None))
    return [(m, st, b) for _, m, st, b in sorted(found, key=lambda c: c[0], reverse=True)]


def latest_checkpoint(folder: Path) -> tuple[Path, Path | None, Path | None] | None:
    """(model, vecnormalize, replay buffer) of the newest checkpoint in ``folder``, or None (whether it
    loads or not: ``--resume`` falls back to older ones, see :func:`checkpoints`)."""
    found = checkpoints(folder)
    return found[0] if found else None


def load_checkpoint(
    ckpt: tuple[Path, Path | None, Path | None],
    algo_cls: Any,
    env: Any,
    norm: bool,
    tb: Path,
) -> tuple[Any, Any]:
    """(model, training env) of one checkpoint: its VecNormalize statistics on ``env`` when the run
    normalises, its model, and (SAC) its replay buffer. ValueError saying which file does not load."""
    model_path, stats, buffer = ckpt
    steps = model_path.stem.split("_")[-2]
    if norm:
        if stats is None:
            raise ValueError(f"its VecNormalize file rl_model_vecnormalize_{steps}_steps.pkl is missing")
        try:
            env = VecNormalize.load(str(stats), env)
        except Exception as err:
            raise ValueError(f"{stats.name} does not load ({type(err).__name__}: {err})") from err
    try:
        model = algo_cls.load(model_path, env=env, device="cpu", tensorboard_log=str(tb))
    except Exception as err:
        raise ValueError(f"{model_path.name} does not load ({type(err).__name__}: {err})") from err
    if isinstance(model, SAC):
        if buffer is None:
            raise ValueError(f"its replay buffer rl_model_replay_buffer_{steps}_steps.pkl is missing")
        try:
            model.load_replay_buffer(buffer)
        except Exception as err:
            raise ValueError(f"{buffer.name} does not load ({type(err).__name__}: {err})") from err
    return model, env


def read_evaluations(path: Path) -> dict[str, Any] | None:
    """The arrays of an earlier ``evaluations.npz`` (timesteps, results, ep_lengths, maybe successes),
    or None if there is none. ValueError saying what is wrong with one that does not load (truncated,
    not a zip, arrays missing) or whose arrays do not fit together (:func:`_evaluations_problem`)."""
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            history = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as err:
        raise ValueError(f"{path} does not load ({type(err).__name__}: {err})") from None
    if not {"timesteps", "results", "ep_lengths"} <= set(history):
        raise ValueError(f"{path} lacks timesteps, results or ep_lengths")
    if problem := _evaluations_problem(history):
        raise ValueError(f"{path} is damaged: {problem}")
    return history


def _evaluations_problem(history: dict[str, Any]) -> str | None:
    """None if an earlier ``evaluations.npz``'s arrays fit together (``timesteps`` (n,), ``results``,
    ``ep_lengths`` and, if present, ``successes`` (n, episodes), numbers), else what does not: SB3
    writes them so, and a file that disagrees was damaged or written by something else."""
    arrays = {k: np.asarray(v) for k, v in history.items()}
    for key in ("timesteps", "results", "ep_lengths"):
        if not np.issubdtype(arrays[key].dtype, np.number):
            return f"{key} holds {arrays[key].dtype} values, not numbers"
    steps = arrays["timesteps"]
    if steps.ndim != 1:
        return f"timesteps has shape {steps.shape}, expected one entry per evaluation"
    n = len(steps)
    rows = [k for k in ("results", "ep_lengths", "successes") if k in arrays]
    if n == 0 and all(arrays[k].size == 0 for k in rows):
        return None  # no evaluation yet
    for key in rows:
        a = arrays[key]
        if a.ndim != 2:
            return f"{key} has shape {a.shape}, expected ({n}, episodes): one row per evaluation"
        if len(a) != n:
            return f"{n} timesteps but {key} has {len(a)} rows"
        if a.shape != arrays["results"].shape:
            return f"{key} has shape {a.shape} but results {arrays['results'].shape}"
    return None


def earlier_wall_time(path: Path, key: str = "wall_time_s") -> float:
    """The ``wall_time_s`` (s) an earlier invocation wrote to ``run.json`` (or another count, ``key``), 0
    if none is readable."""
    try:
        value = json.loads(path.read_text()).get(key, 0.0)
    except (OSError, ValueError, AttributeError):
        return 0.0
    return float(value) if isinstance(value, (int, float)) else 0.0


def check_out(out: Path) -> None:
    """ValueError unless the run folder ``out`` is (or can be made) a folder this process can write.
    Nothing is created here (a refused run leaves no trace): :func:`_make_out` does, once every check
    has passed."""
    for folder in (out, out / "checkpoints"):
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"--out: {folder} exists and is not a folder")
    parent = next(p for p in (out, *out.parents) if p.exists())  # the nearest existing folder
    if not parent.is_dir():
        raise ValueError(f"--out: cannot write to {out}: {parent} is not a folder")
    for folder in (parent, out / "checkpoints"):
        if folder.exists() and not os.access(folder, os.W_OK | os.X_OK):
            raise ValueError(f"--out: cannot write to {out}: {folder} is not writable")


def make_out(out: Path) -> None:
    """Create the run folder and its checkpoints/ (after every check: see :func:`_check_out`)."""
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)


#: The files that make a folder a run's: a fresh run refuses an ``--out`` that holds any of them.
RUN_FILES = (
    "run.json",
    "evaluations.npz",
    "best_model.zip",
    "best_model_vecnormalize.pkl",
    "final_model.zip",
    "vecnormalize.pkl",
)


#: The suffix of a checkpoint's identity file, beside its model zip: the id of the run that saved it.
RUN_ID_SUFFIX = ".run_id"


def run_files(out: Path) -> list[str]:
    """The files of an earlier run in the folder ``out`` (names relative to it; [] for a new or empty
    folder): :data:`RUN_FILES`, checkpoints and TensorBoard logs."""
    if not out.is_dir():
        return []
    found = [name for name in RUN_FILES if (out / name).exists()]
    if (out / "checkpoints").is_dir():
        found += [f"checkpoints/{p.name}" for p in sorted((out / "checkpoints").glob("rl_model_*"))]
    if (out / "tb").is_dir() and any((out / "tb").iterdir()):
        found.append("tb/")
    return found


def run_id_of(out: Path) -> str | None:
    """The id of the run in ``out`` (``run.json``'s ``run_id``), or None: no readable run.json, or one
    written before runs had ids."""
    try:
        value = json.loads((out / "run.json").read_text()).get("run_id")
    except (OSError, ValueError, AttributeError):
        return None
    return value if isinstance(value, str) and value else None


def checkpoint_run_id(model_path: Path) -> str | None:
    """The id of the run that saved the checkpoint ``model_path`` (its identity file), or None."""
    try:
        return model_path.with_suffix(RUN_ID_SUFFIX).read_text().strip() or None
    except OSError:
        return None


def check_run_folder(args: argparse.Namespace, out: Path) -> str:
    """The id of the run ``out`` holds: on ``--resume`` its own (a new one for a run from before ids),
    for a fresh run a new one. ValueError for a fresh run into a folder holding another run's files
    (its checkpoints would later be resumed as this run's)."""
    if args.resume:
        return run_id_of(out) or uuid.uuid4().hex
    found = run_files(out)
    if found:
        shown = ", ".join(found[:3]) + (f" and {len(found) - 3} more" if len(found) > 3 else "")
        raise ValueError(
            f"--out: {out} holds another run's files ({shown}); continue that run with --resume, or give "
            "another --out"
        )
    return uuid.uuid4().hex


def check_evaluations(path: Path, eval_episodes: int) -> None:
    """``--resume``'s check of the evaluation history, before any work: ValueError for an
    ``evaluations.npz`` that does not load or is damaged (continuing without it would let the next
    evaluation replace ``best_model.zip`` whatever the earlier best scored), or whose evaluations ran
    another number of episodes than ``--eval-episodes``."""
    try:
        history = read_evaluations(path)
    except ValueError as err:
        raise ValueError(
            f"--resume: {err}; repair or remove it (the evaluation history then starts afresh)"
        ) from None
    if history is None or not len(history["timesteps"]):
        return
    episodes = history["results"].shape[1]
    if episodes != eval_episodes:
        raise ValueError(
            f"--eval-episodes {eval_episodes} differs from the {episodes} episodes of each evaluation in "
            f"{path}; resume with --eval-episodes {episodes}"
        )
