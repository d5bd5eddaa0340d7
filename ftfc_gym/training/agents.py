"""Training the shipped agents from their recipes, in resumable stages, and their table.

:func:`run_queue` runs, for each stage in turn and each agent in turn, the agent's own
``ftfc-gym train`` command (:func:`recipe_command`) up to that stage's step count (capped at the
recipe's budget), in ``<root>/<name>``. Every call resumes from the run folder's checkpoint, so
the agents advance together and a stopped queue loses at most one checkpoint interval; calling
it again continues where it stopped. Its command line is ``python -m ftfc_gym.cli.agents train
--agents sac-rate-faults,ppo-rate --stages 200000,400000,1000000 --root results/agents``
(:mod:`ftfc_gym.cli.agents`).
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from ftfc_gym.controllers.agents import AGENTS, AGENTS_DIR, AgentRecipe, shipped_agents

__all__ = ["agents_table", "recipe_command", "run_queue"]


def recipe_command(recipe: AgentRecipe, out: str | Path, timesteps: int | None = None
                   ) -> list[str]:
    """The ``ftfc-gym train`` command (argument list) that trains ``recipe`` into ``out``: its
    env keywords as ``--env-kwarg`` options (the envs' defaults give the rest of its
    observation and action contract), its ``hyperparams`` as ``--hyperparam`` options."""
    cmd = ["ftfc-gym", "train", "--algo", recipe.algorithm, "--backend", recipe.backend,
           "--env", recipe.env_id, "--scenario", recipe.scenario]
    for k, v in recipe.env_kwargs.items():
        cmd += ["--env-kwarg", f"{k}={json.dumps(v)}"]
    cmd += ["--timesteps", str(recipe.timesteps if timesteps is None else timesteps),
            "--seed", str(recipe.seed), "--out", str(out)]
    for k, v in recipe.hyperparams.items():
        cmd += ["--hyperparam", f"{k}={json.dumps(v)}"]
    return cmd


def run_queue(names: Sequence[str], stages: Sequence[int], root: str | Path,
              extra: Sequence[str] = ()) -> int:
    """Train ``names`` stage by stage (module docstring); the first non-zero exit status.
    ``extra`` options (``--checkpoint-every``...) are added to every command.

    Args:
        names: agent names (keys of :data:`~ftfc_gym.controllers.agents.AGENTS`).
        stages: step counts (integers >= 1), in the order trained.
        root: the folder of the agents' run folders.
        extra: ``ftfc-gym train`` options added to every command.

    Raises:
        ValueError: an unknown agent (the valid ones are named), no stage, or a stage that is
            no integer >= 1; raised before anything trains.
    """
    bad = [n for n in names if n not in AGENTS]
    if bad:
        raise ValueError(f"unknown agent(s) {bad}; agents: {list(AGENTS)}")
    if not stages:
        raise ValueError("no stage given; stages are step counts, e.g. [200000, 1000000]")
    for stage in stages:
        if isinstance(stage, bool) or not isinstance(stage, int) or stage < 1:
            raise ValueError(f"a stage must be a step count (an integer >= 1), got {stage!r}")
    exe = [sys.executable, "-m", "ftfc_gym.cli.main"]  # this interpreter and this checkout
    for stage in stages:
        for name in names:
            recipe = AGENTS[name]
            cmd = recipe_command(recipe, Path(root) / name, min(stage, recipe.timesteps))
            print(f"[queue] {shlex.join(cmd)}", flush=True)
            rc = subprocess.call([*exe, *cmd[1:], *extra])
            if rc:
                return rc
    return 0


def agents_table() -> str:
    """Markdown table of the shipped agents from their cards: algorithm, the plant version
    trained on (the contract the agent flies: v0's is the paper's 11 surfaces and the
    privileged observation), training, nominal nMAE against the bar and trim hold, survival
    of the fixed scenarios (and how many of those episodes stayed inside the flight
    envelope: held), quality bars."""
    lines = ["| agent | algorithm | trained on | trained steps | sees FDI | "
             "reference scenario nMAE | trim hold | fixed scenarios survived (held) | bars |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name in shipped_agents():
        card = json.loads((AGENTS_DIR / name / "card.json").read_text())
        ev = card["evaluation"]
        ref = next((r for r in ev if r["scenario"] == card["reference_episode"]["scenario"]),
                   None)
        nmae = "-" if ref is None or ref["nmae_mean"] is None else \
            f"{100 * ref['nmae_mean']:.1f} % ({ref['scenario']}, {ref['episodes']} seeds)"
        zero = card.get("zero_nominal_nmae")
        surv = sum(r["survived"] for r in ev)
        held = sum(r["held"] for r in ev)
        total = sum(r["episodes"] for r in ev)
        bars = ", ".join(("met" if b["met"] else "missed") for b in card["quality_bars"]) or "-"
        lines.append(f"| [{name}](../ftfc_gym/controllers/agents/{name}/card.md) | "
                     f"{card['algorithm']} ({card['backend']}) | "
                     f"plant {card.get('plant_version', 'v0')} | "
                     f"{card['training']['trained_timesteps']:,} | "
                     f"{'yes' if card['sees_fdi'] else 'no'} | {nmae} | "
                     f"{'-' if zero is None else f'{100 * zero:.1f} %'} | "
                     f"{surv}/{total} ({held}) | {bars} |")
    return "\n".join(lines) + "\n"
