"""The README is what a user copies from: its training commands must run as written and its budget table must be
the code's. A renamed flag or a changed default otherwise leaves a guide that lies without any test noticing."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from fspgen.train import config_from_argv, train_argv
from fspgen.train.fsp.config import FSP_BUDGETS
from fspgen.train.linear.config import ARS_STEPS

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def readme_commands(program: str) -> list[str]:
    """Every command line of the README's code blocks that starts with ``program`` (continuations joined)."""
    found = []
    for block in re.findall(r"```[a-z]*\n(.*?)```", README, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            if line.strip().startswith(program + " "):
                found.append(line.strip())
    return found


TRAIN_COMMANDS = readme_commands("fspgen train")


def test_the_readme_shows_training_commands() -> None:
    assert len(TRAIN_COMMANDS) >= 10, TRAIN_COMMANDS


@pytest.mark.parametrize("command", TRAIN_COMMANDS, ids=range(len(TRAIN_COMMANDS)))
def test_every_training_command_of_the_readme_parses_and_resolves(command: str) -> None:
    """Each parses; each that starts a run and reads no file an earlier README command writes (``runs/...``)
    also passes the checks a run makes before it starts (the policies it names exist and fit)."""
    argv = train_argv(command)
    config = config_from_argv(argv)
    if "--resume" in argv:  # a resumed run takes its settings from its folder
        return
    resolved = config.resolved()
    reads_a_run = any(a.startswith("runs/") for a, flag in zip(argv[1:], argv) if flag not in ("-o", "--output"))
    if not reads_a_run:
        resolved.check()


BUDGETS_SECTION = README.split("### Budgets count work")[1].split("\n###")[0]


def table_row(label: str) -> list[int]:
    """The numbers of the budget table's row that starts with ``label`` (footnote marks dropped)."""
    rows = [line for line in BUDGETS_SECTION.splitlines() if line.startswith(f"| {label} |")]
    assert len(rows) == 1, f"{label!r}: {len(rows)} rows"
    return [int(re.sub(r"[^0-9]", "", cell.split()[0])) for cell in rows[0].strip("|").split("|")[1:]]


def test_the_readme_budget_table_is_the_codes() -> None:
    legs = table_row("legs")
    assert legs == sorted(FSP_BUDGETS) == sorted(ARS_STEPS)
    assert table_row("FSP search iterations (batch 128)") == [FSP_BUDGETS[n].iterations for n in legs]
    assert table_row("FSP polish steps") == [FSP_BUDGETS[n].polish_steps for n in legs]
    assert table_row("FSP audit episodes per finalist") == [FSP_BUDGETS[n].audit_episodes for n in legs]
    assert table_row("linear ARS steps") == [ARS_STEPS[n] for n in legs]


def test_the_readme_gives_each_command_the_budget_its_comment_names() -> None:
    """The first block's comments name the work a command gets; check the two that name numbers."""
    eight = config_from_argv(["--legs", "8"]).resolved()
    assert (eight.iterations, eight.polish_steps) == (50, 108)
    assert "8 legs: 50 search iterations, 108 polish steps" in README
    short = config_from_argv(["--legs", "2", "--iterations", "40"]).resolved()
    assert short.polish_steps == 70 and "the polish shrinks with it (70 steps)" in README


WALL_CLOCK_ENTRY = "with an fspgen whose `--time-budget` set a run's size"
UNRESOLVED = {"output", "workers", "time_budget", "base", "base_steps", "start_from"}
"""Settings a zoo command may name differently: where it writes, on how many cores, and a base law it trains in the
same command (``--base-steps``) where the entry was given one trained apart (``--base``)."""


@pytest.mark.parametrize("entry", sorted(p.parent.name for p in (ROOT / "exports").glob("fsp-dimx-legs*/README.md")))
def test_every_zoo_entry_names_the_command_that_gives_its_settings(entry: str) -> None:
    """An entry's README gives the ``fspgen train`` command that, with today's defaults, resolves to every setting
    its policy.json records (``meta.args``): the defaults change (recipes, budgets, the polish), and a command that
    resolves to other settings trains another policy. Entries whose size a wall-clock budget set say so instead."""
    import json

    folder = ROOT / "exports" / entry
    text = (folder / "README.md").read_text()
    if WALL_CLOCK_ENTRY in text:
        return
    recorded = json.loads((folder / "policy.json").read_text())["meta"]["args"]
    commands = re.findall(r"^    (fspgen train .*)$", text, re.M)
    assert commands, f"{entry}: no indented fspgen train command"
    argv = train_argv(commands[0].split(" && ")[-1])
    given = dataclasses.asdict(config_from_argv(argv).resolved())
    differ = {k: (v, given[k]) for k, v in recorded.items()
              if k not in UNRESOLVED and v is not None and k in given and given[k] != v}
    assert not differ, f"{entry}: recorded vs its README command: {differ}"
