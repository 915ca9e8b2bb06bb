"""The benchmarks' command lines, as the documents name them (argparse level: nothing is measured here).

Every ``benchmarks/...`` command in README.md and docs/ names a script that exists and whose parser accepts the
arguments shown; every script in benchmarks/ takes ``--quick`` (``.ci/run`` runs each so) and refuses an argument
it does not know. Running them is ``.ci/run``'s job.
"""

from __future__ import annotations

import importlib.util
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ROOT / "benchmarks"
SCRIPTS = sorted(p for p in BENCHMARKS.glob("*.py") if not p.name.startswith("_"))
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SPAN = re.compile(r"`([^`\n]*benchmarks/[^`\n]*)`")
COMMAND = re.compile(r"(?:python\s+)?benchmarks/(\S*)(.*)")


def named_commands() -> list[tuple[str, str, list[str]]]:
    """Return (where, script, arguments) of each ``benchmarks/...`` in a code span of README.md or docs/ (the
    folder named alone and the placeholder ``NAME.py`` left out)."""
    found = []
    for doc in DOCUMENTS:
        for number, line in enumerate(doc.read_text().splitlines(), 1):
            for span in SPAN.findall(line):
                script, rest = COMMAND.search(span).groups()
                if script in ("", "…", "NAME.py"):  # the folder, "benchmarks/…", the placeholder
                    continue
                found.append((f"{doc.relative_to(ROOT)}:{number}", script, shlex.split(rest)))
    return found


def parser(script: Path, monkeypatch):
    """Return ``script``'s argument parser (its module imported under a name of its own, benchmarks/ on the path
    for ``_timing``)."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    spec = importlib.util.spec_from_file_location(f"benchmark_{script.stem}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.parser()


def test_the_documents_name_benchmarks():
    assert {s for _, s, _ in named_commands()} >= {"sweep.py", "roa.py", "chain.py", "aircraft_default.py"}


@pytest.mark.parametrize("where, script, args", named_commands(), ids=lambda v: v if isinstance(v, str) else None)
def test_each_named_command_exists_and_takes_its_arguments(where, script, args, monkeypatch):
    path = BENCHMARKS / script
    assert path.is_file(), f"{where}: benchmarks/{script} does not exist"
    parser(path, monkeypatch).parse_args(args)  # argparse exits 2 on an argument the script does not take


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_each_script_takes_quick_and_refuses_an_unknown_argument(script, monkeypatch, capsys):
    p = parser(script, monkeypatch)
    assert p.parse_args(["--quick"]).quick is True
    assert p.parse_args([]).quick is False
    with pytest.raises(SystemExit) as exc:
        p.parse_args(["--no-such-option"])
    assert exc.value.code == 2
    assert "--no-such-option" in capsys.readouterr().err
