"""docs/cli.md, every subcommand's ``--help`` and the README's command lines, held to one another so they cannot drift.

* every argument of every subcommand's parser is in its table in docs/cli.md, and nothing else is; the default
  there is the parser's, and a range the help states (``range [1, 64]``) is the one the table allows;
* ``rbcad SUBCOMMAND --help`` as typed names every argument of the table;
* every ``rbcad ...`` line of the README and of docs/cli.md parses, and the files it reads are in the repository
  (or written by an earlier line of the same block): the README's commands run as typed in a fresh clone.
"""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path
from typing import Any

import pytest

from rbcad.cli.main import build_parser
from tests.commands import run

pytestmark = pytest.mark.cli

ROOT = Path(__file__).resolve().parent.parent
CLI_MD = (ROOT / "docs" / "cli.md").read_text()
README = (ROOT / "README.md").read_text()


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    actions = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(actions[0].choices)


SUBCOMMANDS = _subcommands()


def _arguments(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """``{name as the table writes it: '--jobs', '-o/--output', 'INPUT': action}`` of a subcommand."""
    out = {}
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        name = "/".join(action.option_strings) if action.option_strings else str(action.metavar or action.dest)
        out[name] = action
    return out


def _table(name: str) -> dict[str, list[str]]:
    """The rows of the subcommand's table in docs/cli.md: ``{argument: [default, allowed, what]}``."""
    match = re.search(rf"^### `rbcad {name}`\n(.*?)(?=^### |\Z)", CLI_MD, re.S | re.M)
    assert match, f"docs/cli.md has no section ### `rbcad {name}`"
    rows = {}
    for line in match.group(1).splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if len(cells) == 4 and cells[0].startswith("`"):
            rows["/".join(re.findall(r"`([^`]+)`", cells[0]))] = cells[1:]
    return rows


def _default(action: argparse.Action) -> str:
    """The parser's default as the table writes it: ``off`` for a flag, ``0,0,1`` for a vector, nothing for none."""
    value: Any = action.default
    if isinstance(action, argparse._StoreTrueAction):
        return "off"
    if value is None or value == []:
        return ""
    if isinstance(value, tuple):
        return ",".join(f"{v:g}" for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


@pytest.mark.parametrize("name", list(SUBCOMMANDS))
def test_the_table_of_each_subcommand_is_its_parser(name: str) -> None:
    arguments, table = _arguments(SUBCOMMANDS[name]), _table(name)
    assert set(table) == set(arguments), f"rbcad {name}: docs/cli.md {sorted(table)} != the parser's {sorted(arguments)}"
    for argument, action in arguments.items():
        default, allowed, _ = table[argument]
        assert default == _default(action), (
            f"rbcad {name} {argument}: docs/cli.md says default {default!r}, the parser {_default(action)!r}"
        )
        stated = re.search(r"range ([\[(][^\])]*[\])])", action.help or "")
        if stated:
            assert stated.group(1) in allowed, f"rbcad {name} {argument}: the help says range {stated.group(1)}, docs/cli.md {allowed!r}"
        if action.choices:
            assert allowed == ", ".join(map(str, action.choices)), f"rbcad {name} {argument}: choices {action.choices} vs {allowed!r}"


@pytest.mark.parametrize("name", list(SUBCOMMANDS))
def test_help_as_typed_names_every_argument_of_the_table(name: str) -> None:
    out = run(name, "--help")
    assert out.returncode == 0 and not out.stderr, out.stderr
    text = " ".join(out.stdout.split())
    for argument in _table(name):
        for spelling in argument.split("/"):
            assert spelling in text, f"rbcad {name} --help does not name {spelling}"


def _command_lines(text: str) -> list[list[list[str]]]:
    """Every ``sh`` block's ``rbcad ...`` commands (``&&`` splits a line), each block a list of argument lists."""
    blocks = []
    for block in re.findall(r"```sh\n(.*?)```", text, re.S):
        commands = []
        for line in block.splitlines():
            for part in line.split("#", 1)[0].split("&&"):
                words = shlex.split(part)
                if words[:1] == ["rbcad"]:
                    commands.append(words[1:])
        if commands:
            blocks.append(commands)
    return blocks


def _reads(argv: list[str]) -> list[str]:
    """The files and folders a command line reads: PATHs of check, INPUT of convert and export (not a name)."""
    namespace = build_parser().parse_args(argv)
    if argv[0] == "check":
        return list(namespace.files)
    if argv[0] in ("convert", "export") and (argv[0] == "convert" or "/" in namespace.input or "." in namespace.input):
        return [namespace.input]
    return []


def _writes(argv: list[str]) -> list[str]:
    namespace = build_parser().parse_args(argv)
    return [str(getattr(namespace, key)) for key in ("output", "out", "stl", "png") if getattr(namespace, key, None)]


@pytest.mark.parametrize("source", ["README.md", "docs/cli.md", "docs/corpora.md"])
def test_every_command_line_shown_parses_and_reads_files_a_clone_has(source: str) -> None:
    blocks = _command_lines((ROOT / source).read_text())
    assert blocks or source == "docs/cli.md"
    for commands in blocks:
        written: set[str] = set()
        for argv in commands:
            try:
                reads = _reads(argv)
            except SystemExit as exc:  # the parser refused it: one line on stderr already
                pytest.fail(f"{source}: rbcad {' '.join(argv)} does not parse (exit {exc.code})")
            missing = [p for p in reads if p not in written and not (ROOT / p).exists()]
            assert not missing, f"{source}: rbcad {' '.join(argv)} reads {missing}, which a clone does not have"
            written.update(_writes(argv))


def test_the_readme_shows_every_subcommand_and_points_to_the_contract() -> None:
    shown = {argv[0] for block in _command_lines(README) for argv in block}
    assert shown == set(SUBCOMMANDS), f"the README's command lines miss {sorted(set(SUBCOMMANDS) - shown)}"
    assert "docs/cli.md" in README
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 130 |"):
        assert code in CLI_MD
