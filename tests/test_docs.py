"""The documentation site: its CLI page covers the whole parser (fast, no Sphinx needed), the generated tables cover
every registered env, and (slow) ``scripts/docs.sh`` builds it and every Python example on its pages runs."""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from eadrl.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXT = DOCS / "_ext"
#: a ``.. code-block:: python`` directive, its options, a blank line and its indented body
PYTHON_BLOCK = re.compile(r"^\.\. code-block:: python\n(?:[ \t]+:[^\n]*\n)*\n((?:(?:[ \t]{3}[^\n]*)?\n)+)", re.MULTILINE)


def _load(name: str) -> ModuleType:
    """A module of ``docs/_ext`` (it is no package), imported with ``docs/_ext`` on the path as Sphinx has it."""
    sys.path.insert(0, str(EXT))
    try:
        spec = importlib.util.spec_from_file_location(name, EXT / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # dataclasses look their module up there
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(EXT))


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (action,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_cli_page_lists_every_subcommand_and_option() -> None:
    cli_reference = _load("cli_reference")
    parser = build_parser()
    rst = "\n".join(cli_reference.cli_rst(parser))
    assert ".. eadrl-cli::" in (DOCS / "cli.rst").read_text(encoding="utf-8")
    for name, subparser in _subcommands(parser).items():
        assert f"\neadrl {name}\n{'-' * len(f'eadrl {name}')}\n" in rst, f"no section for eadrl {name}"
        assert f".. program:: eadrl {name}\n" in rst
        section = rst.split(f".. program:: eadrl {name}\n", 1)[1].split(".. _eadrl-", 1)[0]
        for action in subparser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            name_on_page = action.option_strings[0] if action.option_strings else action.dest
            assert re.search(rf"^\.\. option:: {re.escape(name_on_page)}\b", section, re.MULTILINE), (
                f"eadrl {name} {name_on_page} is not on the CLI page"
            )


def test_env_tables_cover_every_registered_id() -> None:
    pytest.importorskip("sphinx", reason="the docs extra is not installed (scripts/install.sh docs)")
    from eadrl.envs import ENV_IDS

    eadrl_docs = _load("eadrl_docs")
    on_pages = {**eadrl_docs.env_ids("sea"), **eadrl_docs.env_ids("road")}
    assert on_pages == ENV_IDS


def test_reproducing_page_has_every_command_of_results() -> None:
    pytest.importorskip("sphinx", reason="the docs extra is not installed (scripts/install.sh docs)")
    eadrl_docs = _load("eadrl_docs")
    results = (ROOT / "RESULTS.md").read_text(encoding="utf-8")
    blocks = eadrl_docs.markdown_command_blocks(results)
    assert len(blocks) == results.count("```bash")
    assert all(block.code.strip() for block in blocks)


def test_plain_text_docstrings_are_escaped() -> None:
    pytest.importorskip("sphinx", reason="the docs extra is not installed (scripts/install.sh docs)")
    escape = _load("eadrl_docs").escape_plain_markup
    assert escape(["DCPA = |p + v t|, ``|x|`` and *emphasis*"]) == ["DCPA = \\|p + v t\\|, ``|x|`` and *emphasis*"]
    assert escape([":return: (num_envs, *obs_shape) rows", "x *= 2"]) == [
        ":return: (num_envs, \\*obs_shape) rows",
        "x \\*= 2",
    ]
    assert escape(["Example::", "", "    |a| * b", "after |b|"]) == ["Example::", "", "    |a| * b", "after \\|b\\|"]


def _python_examples() -> list[tuple[str, int, str]]:
    examples = []
    for page in sorted(DOCS.glob("*.rst")):
        for index, match in enumerate(PYTHON_BLOCK.finditer(page.read_text(encoding="utf-8"))):
            code = "\n".join(line[3:] for line in match.group(1).splitlines())
            examples.append((page.name, index, code))
    return examples


EXAMPLES = _python_examples()


@pytest.mark.slow
@pytest.mark.parametrize(("page", "index", "code"), EXAMPLES, ids=[f"{page}-{index}" for page, index, _ in EXAMPLES])
def test_python_example_runs(page: str, index: int, code: str, tmp_path: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    env.pop("EADRL_DATA_DIR", None)
    bin_dir = str(Path(sys.executable).parent)  # netgenerate and the other SUMO tools of the environment
    env["PATH"] = bin_dir + os.pathsep + env.get("PATH", "")
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=1200, check=False
    )
    assert result.returncode == 0, f"{page}, Python example {index}:\n{result.stderr[-4000:]}"


@pytest.mark.slow
def test_docs_build() -> None:
    pytest.importorskip("sphinx", reason="the docs extra is not installed (scripts/install.sh docs)")
    venv = Path(sys.executable).parent.parent
    result = subprocess.run(
        [str(ROOT / "scripts" / "docs.sh")],
        cwd=ROOT,
        env={**os.environ, "EADRL_VENV": str(venv)},
        capture_output=True,
        text=True,
        timeout=1800,
        check=False,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-6000:]
    html = DOCS / "_build" / "html"
    assert (html / "index.html").is_file()
    cli_page = (html / "cli.html").read_text(encoding="utf-8")
    for name in _subcommands(build_parser()):
        assert f'id="eadrl-{name}"' in cli_page, f"no section eadrl-{name} on the built CLI page"
    for page in ("installation", "quickstart", "sea", "ais", "road", "eadrl", "reproducing", "results", "api"):
        assert (html / f"{page}.html").is_file(), page
