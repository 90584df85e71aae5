"""The ``eadrl`` command's argparse parser as plain data, for the CLI page of the documentation.

No Sphinx or docutils here: :func:`cli_rst` is the reST of the CLI page (:mod:`eadrl_docs` parses it into the page),
so the tests check that the page covers every subcommand and option without building the documentation.
"""

from __future__ import annotations

import argparse
import copy
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

#: width of the usage lines on the page (argparse wraps at the terminal's width otherwise)
USAGE_COLUMNS = 100


def rst_text(text: str) -> str:
    """Plain text as reST that renders as the same text (every markup character escaped)."""
    return re.sub(r"([\\`*_|\[\]<>:])", r"\\\1", " ".join(str(text).split()))


def rst_literal(text: Any) -> str:
    """Text as an inline literal (``...``)."""
    text = " ".join(str(text).split())
    return f"``{text}``" if text else ""


@dataclass(frozen=True)
class Option:
    """One argument of a command: ``flags`` (empty for a positional), how it is written, what it does."""

    flags: tuple[str, ...]
    dest: str
    signature: str
    help: str
    default: Any
    choices: tuple[str, ...] | None
    required: bool


@dataclass(frozen=True)
class Command:
    """One subcommand: ``eadrl <name>``, its one-line help, its usage and its arguments."""

    name: str
    help: str
    usage: str
    options: tuple[Option, ...]


@contextmanager
def _columns(width: int) -> Iterator[None]:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(width)
    try:
        yield
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


def subcommand_action(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    """The parser's subcommands (the one ``add_subparsers`` action)."""
    found = [action for action in parser._actions if isinstance(action, argparse._SubParsersAction)]
    if len(found) != 1:
        raise ValueError(f"expected one set of subcommands in {parser.prog}, found {len(found)}")
    return found[0]


def _metavar(action: argparse.Action) -> str:
    formatter = argparse.HelpFormatter("eadrl")
    if action.choices is not None and action.metavar is None:  # the choices are listed apart: name the value
        action = copy.copy(action)
        action.metavar = action.dest.upper() if action.option_strings else action.dest
    if not action.option_strings:  # a positional: its name as argparse writes it
        return formatter._format_args(action, formatter._get_default_metavar_for_positional(action))
    if action.nargs == 0:
        return ""
    return formatter._format_args(action, formatter._get_default_metavar_for_optional(action))


def _option(action: argparse.Action) -> Option:
    args = _metavar(action)
    if action.option_strings:
        signature = ", ".join(f"{flag} {args}".rstrip() for flag in action.option_strings)
    else:
        signature = args
    help_text = argparse.HelpFormatter("eadrl")._expand_help(action) if action.help else ""  # %(default)s etc.
    choices = tuple(str(choice) for choice in action.choices) if action.choices is not None else None
    return Option(
        flags=tuple(action.option_strings),
        dest=action.dest,
        signature=signature,
        help=help_text,
        default=action.default,
        choices=choices,
        required=bool(action.required),
    )


def cli_commands(parser: argparse.ArgumentParser) -> list[Command]:
    """Every subcommand of ``parser`` in the order ``--help`` lists them, with every argument but ``--help``."""
    subcommands = subcommand_action(parser)
    helps = {choice.dest: choice.help or "" for choice in subcommands._choices_actions}
    commands = []
    with _columns(USAGE_COLUMNS):
        for name, subparser in subcommands.choices.items():
            options = tuple(_option(action) for action in subparser._actions if not isinstance(action, argparse._HelpAction))
            usage = subparser.format_usage().strip()
            commands.append(Command(name=name, help=helps.get(name, ""), usage=usage, options=options))
    return commands


def main_usage(parser: argparse.ArgumentParser) -> str:
    """The top-level usage line (``eadrl [-h] {demo,train,...} ...``)."""
    with _columns(USAGE_COLUMNS):
        return parser.format_usage().strip()


def default_text(option: Option) -> str | None:
    """The default worth stating on the page: None for flags, unset options and defaults the help already gives."""
    if option.default in (None, False, argparse.SUPPRESS) or option.required or "default" in option.help:
        return None
    if isinstance(option.default, list | tuple):
        return " ".join(str(value) for value in option.default) if option.default else None
    return str(option.default)


def cli_rst(parser: argparse.ArgumentParser) -> list[str]:
    """The CLI page's generated reST: the top-level usage, then one section (``eadrl-<name>``) per subcommand with an
    ``.. option::`` per argument."""
    commands, usage = cli_commands(parser), main_usage(parser)
    lines = [".. program:: eadrl", "", ".. code-block:: text", "", f"   {usage}", ""]
    lines += ["Commands:", ""]
    lines += [f"* :ref:`eadrl {command.name} <eadrl-{command.name}>`: {rst_text(command.help)}" for command in commands]
    lines.append("")
    for command in commands:
        title = f"eadrl {command.name}"
        lines += [f".. _eadrl-{command.name}:", "", title, "-" * len(title), ""]
        if command.help:
            lines += [rst_text(command.help[0].upper() + command.help[1:]) + ".", ""]
        lines += [".. code-block:: text", ""]
        lines += [f"   {line}" for line in command.usage.splitlines()]
        lines += ["", f".. program:: eadrl {command.name}", ""]
        for option in command.options:
            lines += [f".. option:: {option.signature}", ""]
            description = rst_text(option.help) if option.help else ""
            extras = []
            if option.required:
                extras.append("required")
            if option.choices:
                extras.append("choices: " + ", ".join(rst_literal(choice) for choice in option.choices))
            default = default_text(option)
            if default is not None:
                extras.append(f"default: {rst_literal(default)}")
            if extras:
                joined = "; ".join(extras)
                description = f"{description} ({joined})" if description else joined[0].upper() + joined[1:]
            lines += [f"   {description}" if description else "   (no help text)", ""]
    return lines
