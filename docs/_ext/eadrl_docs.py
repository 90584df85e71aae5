"""The documentation's own Sphinx extension: pages generated from the code, and plain-text docstrings made safe.

Directives (each reads the code at build time, so the pages follow it):

* ``.. eadrl-cli::`` every subcommand of ``eadrl.cli.build_parser()`` with its usage and options (``.. program::``
  / ``.. option::``, so ``:option:`eadrl train --steps``` links to it);
* ``.. eadrl-env-ids:: sea|road`` the registered gymnasium ids of a world, their classes and summaries;
* ``.. eadrl-settings:: module.ConfigClass`` every field of an env config: default, unit, range, meaning;
* ``.. eadrl-task:: sea|road`` with ``:part: observation|actions|rewards|terminations|manoeuvres`` (and
  ``:config: key=value ...``) the declared observation features, action entries, reward terms with their default
  weights, termination reasons or classic manoeuvres of the world's task;
* ``.. eadrl-results-commands:: ../RESULTS.md`` every shell block of a markdown file under its section's title.

The docstrings are plain text with reST roles: ``|v|`` is an absolute value and ``*=`` an operator there, not
reST substitutions or emphasis. :func:`escape_plain_markup` escapes such characters before they are parsed.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import cli_reference
import yaml
from cli_reference import rst_literal, rst_text
from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

# --------------------------------------------------------------------------------------------- docstring escaping

#: inline literals and interpreted text (roles), whose characters are never markup
_LITERAL = re.compile(r"``.+?``|(?::[\w:.+-]+:)?`[^`]+`_{0,2}")
#: directives whose bodies are code, not reST
_CODE_DIRECTIVE = re.compile(r"^\s*\.\. (code-block|code|sourcecode|math|literalinclude|highlight)::")
#: a grid table's line (``| a | b |``, ``+---+``) or a line block's (``| text``)
_TABLE_OR_LINE_BLOCK = re.compile(r"^\s*(\|\s|[+|].*[+|]\s*$)")
_CLOSING_STAR = re.compile(r"(?<=\S)\*(?!\*)")
_OPENERS = " \t([{<'\"-/:"


def _escape_stars(text: str) -> str:
    """Escape each single ``*`` that opens emphasis no ``*`` on the same line closes (``*obs_shape``, ``x *= 2``)."""
    out, i = [], 0
    while i < len(text):
        char = text[i]
        if char == "*" and text[i : i + 2] != "**" and (i == 0 or text[i - 1] != "*"):
            opens = (i == 0 or text[i - 1] in _OPENERS) and i + 1 < len(text) and not text[i + 1].isspace()
            if opens:
                closing = _CLOSING_STAR.search(text, i + 2)
                if closing is None:
                    out.append("\\*")
                    i += 1
                    continue
                out.append(text[i : closing.end()])  # the emphasis, closing star included
                i = closing.end()
                continue
        out.append(char)
        i += 1
    return "".join(out)


def _escape_line(line: str) -> str:
    """``|`` escaped everywhere and lone ``*`` escaped, outside inline literals and roles."""
    parts, last = [], 0
    for match in _LITERAL.finditer(line):
        parts.append(_escape_stars(line[last : match.start()].replace("|", "\\|")))
        parts.append(match.group(0))
        last = match.end()
    parts.append(_escape_stars(line[last:].replace("|", "\\|")))
    return "".join(parts)


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def escape_plain_markup(lines: list[str]) -> list[str]:
    """The docstring ``lines`` with plain-text ``|`` and lone ``*`` escaped; literal blocks, code directives and
    grid-table and line-block lines are left as they are."""
    out: list[str] = []
    literal_indent: int | None = None  # inside a literal block: the indent of the paragraph that opened it
    for line in lines:
        stripped = line.strip()
        if literal_indent is not None:
            if not stripped or _indent(line) > literal_indent:
                out.append(line)
                continue
            literal_indent = None
        if _TABLE_OR_LINE_BLOCK.match(line) or _CODE_DIRECTIVE.match(line):
            out.append(line)
        else:
            out.append(_escape_line(line))
        if _CODE_DIRECTIVE.match(line) or (stripped.endswith("::") and not stripped.startswith(".. ")):
            literal_indent = _indent(line)
    return out


def _process_docstring(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    lines[:] = escape_plain_markup(lines)


# ------------------------------------------------------------------------------------------------- reST helpers


def list_table(header: Sequence[str], rows: Iterable[Sequence[str]], widths: Sequence[int] | None = None) -> list[str]:
    """A ``list-table`` directive of reST cells."""
    lines = [".. list-table::", "   :header-rows: 1"]
    if widths:
        lines.append(f"   :widths: {' '.join(str(w) for w in widths)}")
    lines.append("")
    for row in [header, *rows]:
        for column, cell in enumerate(row):
            lines.append(f"   {'*' if column == 0 else ' '} - {cell}")
    lines.append("")
    return lines


def docstring_summary(obj: Any) -> str:
    """The first paragraph of ``obj``'s docstring, joined into one line (reST as written, plain markup escaped)."""
    doc = inspect.getdoc(obj) or ""
    paragraph = doc.split("\n\n")[0]
    return " ".join(escape_plain_markup(paragraph.splitlines()))


class _GeneratedDirective(SphinxDirective):
    """A directive whose content is reST generated from the code, parsed in place (titles allowed)."""

    def generate(self) -> list[str]:
        raise NotImplementedError

    def run(self) -> list[nodes.Node]:
        source = f"<generated by {self.name}>"
        content = StringList()
        for line in self.generate():
            content.append(line, source)
        holder = nodes.section()
        holder.document = self.state.document
        nested_parse_with_titles(self.state, content, holder)
        return holder.children


# ------------------------------------------------------------------------------------------------------- the CLI


class CliDirective(_GeneratedDirective):
    """``.. eadrl-cli::``: the reference of every ``eadrl`` subcommand, from its argparse parser."""

    def generate(self) -> list[str]:
        from eadrl.cli import build_parser

        parser = build_parser()
        return cli_reference.cli_rst(parser)


# ------------------------------------------------------------------------------------------------- env reference

WORLDS = ("sea", "road")


def env_ids(world: str) -> dict[str, str]:
    """The registered eadrl ids of a world (``eadrl/Sea...`` or ``eadrl/Road...``) and their entry points."""
    import gymnasium

    import eadrl  # noqa: F401 - registers the ids

    prefix = {"sea": "eadrl/Sea", "road": "eadrl/Road"}[world]
    return {env_id: str(spec.entry_point) for env_id, spec in gymnasium.registry.items() if env_id.startswith(prefix)}


def _load(entry_point: str) -> Any:
    module, _, attribute = entry_point.partition(":")
    return getattr(importlib.import_module(module), attribute)


def _world_argument(argument: str) -> str:
    return directives.choice(argument, WORLDS)


class EnvIdsDirective(_GeneratedDirective):
    """``.. eadrl-env-ids:: sea|road``: a table of the world's registered ids."""

    required_arguments = 1

    def generate(self) -> list[str]:
        world = _world_argument(self.arguments[0])
        rows = []
        for env_id, entry_point in env_ids(world).items():
            cls = _load(entry_point)
            target = f"{cls.__module__}.{cls.__qualname__}"
            rows.append((rst_literal(env_id), f":class:`~{target}`", docstring_summary(cls)))
        return list_table(("id", "class", "what"), rows, widths=(25, 20, 55))


def _config_class(path: str) -> type:
    module, _, name = path.rpartition(".")
    cls = getattr(importlib.import_module(module), name)
    if not dataclasses.is_dataclass(cls):
        raise ValueError(f"{path} is not a dataclass config")
    return cls


class SettingsDirective(_GeneratedDirective):
    """``.. eadrl-settings:: module.Config``: every field of a config dataclass declared with ``setting``."""

    required_arguments = 1

    def generate(self) -> list[str]:
        cls = _config_class(self.arguments[0])
        rows = []
        for field in dataclasses.fields(cls):
            if field.default is not dataclasses.MISSING:
                default = field.default
            elif field.default_factory is not dataclasses.MISSING:
                default = field.default_factory()
            else:
                default = "(required)"
            low, high = field.metadata.get("low"), field.metadata.get("high")
            span = "" if low is None and high is None else f"[{'' if low is None else low}, {'' if high is None else high}]"
            rows.append(
                (
                    rst_literal(field.name),
                    rst_literal(repr(default)),
                    rst_text(field.metadata.get("unit", "")),
                    rst_text(span),
                    rst_text(field.metadata.get("doc", "")),
                )
            )
        return list_table(("setting", "default", "unit", "range", "meaning"), rows, widths=(18, 18, 6, 10, 48))


def _task(world: str, config: dict[str, Any]) -> Any:
    if world == "sea":
        from eadrl.envs.maritime.task import MaritimeTask

        return MaritimeTask(config)
    from eadrl.envs.road.task import RoadTask

    return RoadTask(config)  # reads the network; SUMO starts only at a reset


_SLOT = re.compile(r"^([a-z]+)(\d+)_(.+)$")


def feature_rows(features: Sequence[Any]) -> list[tuple[str, str, Any]]:
    """(entry, name, feature) per feature; a repeated slot (``target0_x``, ``target1_x``, ...) is shown once, as
    ``target<k>_x`` at entry ``first + size k``."""
    slots: dict[str, dict[int, int]] = {}  # prefix -> k -> features in slot k
    for feature in features:
        match = _SLOT.match(feature.name)
        if match:
            counts = slots.setdefault(match.group(1), {})
            counts[int(match.group(2))] = counts.get(int(match.group(2)), 0) + 1
    rows = []
    for index, feature in enumerate(features):
        match = _SLOT.match(feature.name)
        if match is None or len(slots[match.group(1)]) < 2:
            rows.append((str(index), feature.name, feature))
        elif match.group(2) == "0":
            prefix, counts = match.group(1), slots[match.group(1)]
            name = f"{prefix}<k>_{match.group(3)}, k = 0 ... {max(counts)}"
            rows.append((f"{index} + {counts[0]} k", name, feature))
    return rows


class TaskDirective(_GeneratedDirective):
    """``.. eadrl-task:: sea|road`` with ``:part:``: a generated table of the world's task declarations."""

    required_arguments = 1
    option_spec = {  # noqa: RUF012 - docutils' attribute
        "part": lambda argument: directives.choice(
            argument, ("observation", "actions", "rewards", "terminations", "manoeuvres")
        ),
        "config": directives.unchanged,
    }

    def _config(self) -> dict[str, Any]:
        config = {}
        for item in (self.options.get("config") or "").split():
            key, _, value = item.partition("=")
            config[key] = yaml.safe_load(value)
        return config

    def generate(self) -> list[str]:
        world = _world_argument(self.arguments[0])
        part = self.options.get("part", "observation")
        task = _task(world, self._config())
        try:
            return getattr(self, f"_{part}")(task)
        finally:
            task.close()

    @staticmethod
    def _feature_table(features: Sequence[Any]) -> list[str]:
        rows = [
            (
                rst_text(entry),
                rst_literal(name),
                rst_text(feature.unit),
                rst_text(f"[{feature.low:g}, {feature.high:g}]"),
                rst_text(feature.description),
            )
            for entry, name, feature in feature_rows(features)
        ]
        return list_table(("entry", "feature", "unit", "raw range", "meaning"), rows, widths=(8, 30, 6, 14, 42))

    def _observation(self, task: Any) -> list[str]:
        return [
            f"{len(task.layout)} entries; each raw value is mapped from its range to [-1, 1] (clipped).",
            "",
            *self._feature_table(task.layout.features),
        ]

    def _actions(self, task: Any) -> list[str]:
        return self._feature_table(task.action_features)

    def _rewards(self, task: Any) -> list[str]:
        weights = task.config.reward_weights
        rows = [(rst_literal(name), rst_literal(weights.get(name, ""))) for name in task.reward_term_names]
        return list_table(("reward term", "default weight"), rows)

    def _terminations(self, task: Any) -> list[str]:
        return [", ".join(rst_literal(reason) for reason in task.termination_reasons), ""]

    def _manoeuvres(self, task: Any) -> list[str]:
        manoeuvres = task.manoeuvres
        if manoeuvres is None:
            return ["None declared with these settings (EADRL then uses a grid over the action box).", ""]
        rows = [
            (rst_literal(name), rst_literal(", ".join(f"{value:.3g}" for value in action)), rst_text(description))
            for name, action, description in zip(manoeuvres.names, manoeuvres.actions, manoeuvres.descriptions, strict=True)
        ]
        return list_table(("manoeuvre", "action", "meaning"), rows, widths=(18, 14, 68))


# ------------------------------------------------------------------------------------------------ RESULTS.md

_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_FENCE = re.compile(r"^(```+|~~~+)\s*([\w+-]*)")


@dataclasses.dataclass(frozen=True)
class CommandBlock:
    """A fenced shell block of a markdown file, with the headings above it (level, text), outermost first."""

    headings: tuple[tuple[int, str], ...]
    code: str


def markdown_command_blocks(text: str, languages: Sequence[str] = ("bash", "sh", "shell", "console")) -> list[CommandBlock]:
    """Every fenced block in ``languages`` of a markdown text, with its headings (fences inside others skipped)."""
    headings: list[tuple[int, str]] = []
    blocks: list[CommandBlock] = []
    fence: str | None = None
    language, lines = "", []
    for line in text.splitlines():
        if fence is not None:
            if line.strip().startswith(fence) and not line.strip()[len(fence) :].strip():
                if language in languages:
                    blocks.append(CommandBlock(tuple(headings), "\n".join(lines)))
                fence = None
            else:
                lines.append(line)
            continue
        opening = _FENCE.match(line.strip())
        if opening:
            fence, language, lines = opening.group(1), opening.group(2), []
            continue
        heading = _HEADING.match(line)
        if heading:
            level = len(heading.group(1))
            headings = [(lvl, title) for lvl, title in headings if lvl < level] + [(level, heading.group(2))]
    return blocks


def _markdown_inline(text: str) -> str:
    """A markdown heading's text as reST: backtick code as literals, the rest escaped."""
    parts = re.split(r"(`[^`]+`)", text)
    return "".join(rst_literal(part[1:-1]) if part.startswith("`") else rst_text(part) for part in parts if part)


class ResultsCommandsDirective(_GeneratedDirective):
    """``.. eadrl-results-commands:: ../RESULTS.md``: every shell block of the file, under its section's title."""

    required_arguments = 1

    def generate(self) -> list[str]:
        path = (Path(self.env.srcdir) / self.arguments[0]).resolve()
        self.env.note_dependency(str(path))
        blocks = markdown_command_blocks(path.read_text(encoding="utf-8"))
        if not blocks:
            raise self.error(f"{path}: no shell blocks")
        lines: list[str] = []
        section = None
        for block in blocks:
            top = next((title for level, title in block.headings if level == 2), "")
            if top != section:
                section = top
                title = " ".join(_markdown_inline(top).split()) or "Commands"
                lines += [title, "-" * max(len(title), 3), ""]
            inner = [title for level, title in block.headings if level > 2]
            if inner:
                lines += [f".. rubric:: {' / '.join(_markdown_inline(title) for title in inner)}", ""]
            lines += [".. code-block:: bash", ""]
            lines += [f"   {line}" if line.strip() else "" for line in block.code.splitlines()]
            lines.append("")
        return lines


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("autodoc-process-docstring", _process_docstring, priority=600)  # after napoleon (500)
    app.add_directive("eadrl-cli", CliDirective)
    app.add_directive("eadrl-env-ids", EnvIdsDirective)
    app.add_directive("eadrl-settings", SettingsDirective)
    app.add_directive("eadrl-task", TaskDirective)
    app.add_directive("eadrl-results-commands", ResultsCommandsDirective)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
