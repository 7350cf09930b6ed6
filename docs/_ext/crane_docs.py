"""Sphinx extension: the env's reference pages, generated from the code at build time.

On ``builder-inited`` it writes markdown fragments into ``docs/_generated/`` (not committed), which
the pages pull in with MyST's ``{include}``:

- the observation, reward and info tables, from :mod:`crane_env.envs.contract` (the functions that
  ``python -m crane_env.envs.contract`` prints);
- the environment's class docstring, as markdown (it is written in markdown, as Gymnasium's are);
- the tracks, the seed ranges, the options and their defaults, from :mod:`crane_env.envs.tracks`
  and :class:`crane_env.envs.episode.EnvOptions`;
- the shipped models' training records, from ``agents/models/*/run.json`` and ``selection.json``.

On ``autodoc-process-docstring`` it turns the markdown that some docstrings carry (pipe tables,
``## headings``, fenced code) into reStructuredText, so that autodoc renders them without warnings.
"""

from __future__ import annotations

import ast
import copy
import dataclasses
import inspect
import io
import json
import math
import re
import textwrap
import tokenize
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx

DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent
OUT = DOCS / "_generated"

# the code's citations of the model page's sections, "docs/model.md §N" (also in their older spelling)
_MODEL_CITE = re.compile(r"docs/model\.md §(\d+)")


def _model_links(text: str) -> str:
    """Links into the model page (its labels ``model-sN``) for the code's citations of its sections."""
    return _MODEL_CITE.sub(lambda m: f"{{ref}}`model §{m[1]} <model-s{m[1]}>`", text)


def _rst_roles_to_myst(text: str) -> str:
    """``:role:`target``` (reStructuredText) as MyST's ``{role}`target```."""
    return re.sub(r":(py:)?(mod|class|func|meth|data|attr|exc|obj):`", r"{\2}`", text)


# --- the fragments ---------------------------------------------------------------------------------
def env_docstring() -> str:
    from crane_env.envs import CraneWindEnv

    doc = inspect.cleandoc(CraneWindEnv.__doc__ or "")
    return _model_links(_rst_roles_to_myst(doc))


def observation() -> str:
    from crane_env.envs import contract

    return contract.observation_table()


def reward_parameters() -> str:
    from crane_env.envs import contract

    rows = ["| Parameter | Default | Unit |", "|---|---|---|"]
    rows += [f"| `{k}` | {v:g} | {u} |" for k, (v, u) in contract.REWARD_PARAMETERS.items()]
    return "\n".join(rows)


def info() -> str:
    from crane_env.envs import contract

    return contract.info_table()


def tracks() -> str:
    from crane_env.envs.tracks import TRACKS

    # two tables, so that each fits a 1280 px window: what the tracks are, then the options making them
    rows = ["| Track | Id | Task | Load | Wind |", "|---|---|---|---|---|"]
    options = ["| Track | `CraneWindEnv` options |", "|---|---|"]
    for t in TRACKS:
        kwargs = ", ".join(f"`{k}={v!r}`" for k, v in t.kwargs.items()) or "(the defaults)"
        rows.append(f"| `{t.name}` | `{t.id}` | {t.task} | {t.load} | {t.wind} |")
        options.append(f"| `{t.name}` | {kwargs} |")
    return _model_links("\n".join(rows) + "\n\n" + "\n".join(options))


def seeds() -> str:
    from crane_env.envs import tracks as tr

    rows = ["| Use | Seeds |", "|---|---|"]
    rows.append(
        f"| evaluation (the leaderboard) | {tr.EVALUATION_SEEDS.start}–{tr.EVALUATION_SEEDS.stop - 1} |"
    )
    rows.append(
        f"| checkpoint selection, design choices | {tr.SELECTION_SEEDS.start}–{tr.SELECTION_SEEDS.stop - 1} |"
    )
    rows.append(f"| training (`training_seed(run_seed, i)`) | from {tr.TRAINING_SEED_BASE:,} on |")
    return "\n".join(rows)


def _field_comments(cls: type) -> dict[str, str]:
    """The trailing ``# comment`` of each field line in a dataclass's source."""
    source = textwrap.dedent(inspect.getsource(cls))
    lines = source.splitlines()
    comments: dict[str, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            line = lines[tok.start[0] - 1]
            m = re.match(r"\s+(\w+)\s*:", line)
            if m:
                comments[m[1]] = tok.string.lstrip("# ").strip()
    return comments


def _argument_notes() -> dict[str, tuple[str, bool]]:
    """What the env docstring's *Arguments* bullets (``* ``name``: text``) say of each option, and
    whether the bullet is the option's own (not shared with others)."""
    from crane_env.envs import CraneWindEnv

    doc = inspect.cleandoc(CraneWindEnv.__doc__ or "")
    section = doc.split("## Arguments", 1)[-1].split("\n## ", 1)[0]
    notes: dict[str, tuple[str, bool]] = {}
    for item in re.split(r"\n\* ", "\n" + section)[1:]:
        head, _, text = item.partition(": ")
        text = " ".join(text.split()).split("; ``")[0].split("\n")[0].rstrip(".")
        names = re.findall(r"``(\w+)``", head)
        for name in names:
            notes.setdefault(name, (text, len(names) == 1))
    return notes


def options() -> str:
    from crane_env.envs.episode import RESET_OPTIONS, EnvOptions

    comments = _field_comments(EnvOptions)
    described = _argument_notes()
    hints = {n.target.id: ast.unparse(n.annotation) for n in _class_body(EnvOptions) if _is_field(n)}  # type: ignore[attr-defined]
    rows = ["| Option | Type | Default | Meaning | Per `reset` |", "|---|---|---|---|---|"]
    for f in dataclasses.fields(EnvOptions):
        default = "—" if f.default is dataclasses.MISSING else _short_repr(f.default)
        reset = "yes" if f.name in RESET_OPTIONS else ""
        text, own = described.get(f.name, ("", False))
        note = text if own or not comments.get(f.name) else comments[f.name]
        note = _model_links(_rst_roles_to_myst(note)).replace("|", "\\|")
        hint = hints.get(f.name, "").replace("|", "\\|")  # a pipe inside a table cell
        rows.append(f"| `{f.name}` | `{hint}` | `{default}` | {note} | {reset} |")
    return "\n".join(rows)


def _class_body(cls: type) -> list[ast.stmt]:
    return ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body  # type: ignore[attr-defined,no-any-return]


def _is_field(node: ast.stmt) -> bool:
    return isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)


def _short_repr(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value)


def shipped_models() -> str:
    rows = [
        "| Model | Env-steps | Wall time | Shipped | Selection score |",
        "|---|---|---|---|---|",
    ]
    commands = []
    for folder in sorted((ROOT / "agents" / "models").iterdir()):
        run_file, sel_file = folder / "run.json", folder / "selection.json"
        if not run_file.is_file():
            continue
        run = json.loads(run_file.read_text())
        sel = json.loads(sel_file.read_text()) if sel_file.is_file() else {}
        steps = f"{run['final_timesteps']:,}"
        if run.get("schedule"):
            steps += f" decisions (episodes); {run['control_steps']:,} control steps"
        wall = f"{run['wall_time_s'] / 60:.0f} min ({run['wall_time_s']:.0f} s)"
        best = sel.get("best", {})
        n_tracks = len(sel.get("tracks", ()))
        n = sel.get("episodes", 0) * n_tracks
        first = sel.get("seed", 0)
        last = first + sel.get("episodes", 1) - 1
        if best:
            at = "the final model" if best["steps"] == run["final_timesteps"] else f"at {best['steps']:,}"
            chosen = f"{at}, best of {len(sel.get('scores', ()))}"
            score = (
                f"{best['success_rate']:.0%} of {n} (seeds {first}–{last} × {n_tracks} tracks); "
                + (
                    f"settle excess {_seconds(best['track_settle_excess'])} (mean of the tracks' medians); "
                    if "track_settle_excess" in best
                    else f"median settle excess {_seconds(best.get('median_settle_excess'))}; "
                )
                + f"median final error {best['median_final_error']:.3f} m"
            )
        else:
            chosen = score = "—"
        rows.append(f"| `{folder.name}` | {steps} | {wall} | {chosen} | {score} |")
        today = _todays_command(run)
        text = (
            f"- `{folder.name}`, as its `run.json` records it:\n\n  ```bash\n  python {run['command']}\n  ```"
        )
        if today and today != run["command"]:
            text += f"\n\n  with today's hyperparameter files:\n\n  ```bash\n  python {today}\n  ```"
        commands.append(text)
    return "\n".join(rows) + "\n\nThe commands, from the repository root:\n\n" + "\n".join(commands)


def _todays_command(run: dict[str, Any]) -> str | None:
    """The run's command with ``--config`` replaced by the file and block that hold its hyperparameters
    today (found by comparing them), or None where the training code cannot be imported."""
    try:
        import yaml

        from agents.learning import training
    except ImportError:  # the docs extra alone: the training extras are missing
        return None
    recorded = copy.deepcopy(run["hyperparams"])
    # SB3's SAC once wrote its default use_sde=False into policy_kwargs in place (see test_agents)
    if recorded.get("policy_kwargs", {}).get("use_sde") is False:
        del recorded["policy_kwargs"]["use_sde"]
    for wrappers in (recorded.get("env_wrapper", []), recorded.get("vec_env_wrapper", [])):
        for wrapper in wrappers:  # the wrappers' modules as named since agents/ has subpackages
            for name in list(wrapper):
                if not name.startswith("agents.learning."):
                    wrapper[name.replace("agents.", "agents.learning.", 1)] = wrapper.pop(name)
    for path in sorted(training.HYPERPARAMS.glob("*.yml")):
        for block in yaml.safe_load(path.read_text()) or {}:
            if training.load_hyperparams(path, block) != recorded:
                continue
            args = re.sub(r"--(config|env) \S+ ?", "", run["command"]).split()
            extra = [] if path.name == f"{run['algo']}.yml" else ["--config", path.name]
            if block != "CraneWind-v0":
                extra += ["--env", block]
            return " ".join(args[:3] + extra + args[3:])
    return None


def _seconds(value: float | None) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.1f} s"


FRAGMENTS: dict[str, Callable[[], str]] = {
    "env_docstring": env_docstring,
    "observation": observation,
    "reward_parameters": reward_parameters,
    "info": info,
    "tracks": tracks,
    "seeds": seeds,
    "options": options,
    "shipped_models": shipped_models,
}


def write_fragments(app: Sphinx | None = None) -> None:
    OUT.mkdir(exist_ok=True)
    for name, make in FRAGMENTS.items():
        text = make().rstrip() + "\n"
        path = OUT / f"{name}.md"
        if not path.is_file() or path.read_text() != text:  # unchanged files keep Sphinx's cache
            path.write_text(text)


# --- markdown inside docstrings, for autodoc -------------------------------------------------------
_SEPARATOR = re.compile(r"^\s*\|(\s*:?-{3,}:?\s*\|)+\s*$")


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _inline(text: str) -> str:
    """Markdown's single-backtick code as reStructuredText's double backticks."""
    return re.sub(r"(?<![`:\w])`([^`]+)`(?!`)", r"``\1``", text)


def markdown_to_rst(lines: list[str]) -> list[str]:
    """Pipe tables, ``#`` headings and fenced code in a docstring, as reStructuredText."""
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        indent = line[: len(line) - len(line.lstrip())]
        if stripped.startswith("|") and i + 1 < len(lines) and _SEPARATOR.match(lines[i + 1]):
            rows = [_cells(line)]
            i += 2
            while i < len(lines) and lines[i].strip().startswith("|"):
                rows.append(_cells(lines[i]))
                i += 1
            out += ["", f"{indent}.. list-table::", f"{indent}   :header-rows: 1", ""]
            for row in rows:
                for k, cell in enumerate(row):
                    bullet = "* -" if k == 0 else "  -"
                    out.append(f"{indent}   {bullet} {_inline(cell) or ' '}")
            out.append("")
            continue
        heading = re.match(r"^#{1,6}\s+(.*)$", stripped)
        if heading:
            out += ["", f"{indent}.. rubric:: {heading[1]}", ""]
            i += 1
            continue
        fence = re.match(r"^```(\w*)\s*$", stripped)
        if fence:
            out += ["", f"{indent}.. code-block:: {fence[1] or 'text'}", ""]
            i += 1
            while i < len(lines) and lines[i].strip() != "```":
                out.append(f"{indent}   {lines[i][len(indent) :]}" if lines[i].strip() else "")
                i += 1
            out.append("")
            i += 1
            continue
        out.append(_escape_pipes(line))
        i += 1
    return out


def _escape_pipes(line: str) -> str:
    """``|x|`` in prose (an absolute value) is a substitution in reStructuredText: escape it."""
    parts = re.split(r"(``.*?``)", line)
    return "".join(p if p.startswith("``") else p.replace("|", r"\|") for p in parts)


def process_docstring(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    if name == "crane_env.envs.crane_wind.CraneWindEnv" or name == "crane_env.envs.CraneWindEnv":
        # its docstring is the environment page (rendered there as markdown): point to it
        lines[:] = [
            "The ``CraneWind-v0`` environment. Its docstring (spaces, reward, start, end, arguments,",
            "version history) is rendered on :doc:`/environment`.",
        ]
        return
    lines[:] = [
        _MODEL_CITE.sub(lambda m: f":ref:`model §{m[1]} <model-s{m[1]}>`", line)
        for line in markdown_to_rst(lines)
    ]


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("builder-inited", write_fragments)
    # before napoleon's handler, so that it sees reStructuredText
    app.connect("autodoc-process-docstring", process_docstring, priority=400)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
