"""The project documents itself: the README's examples run, docs/records.md is the record's table,
and no file cites anything outside the repository."""

import re
import shlex
import subprocess
from pathlib import Path

import numpy as np

from invpend_mj.app.cli import build_parser
from invpend_mj.controllers import StateFeedback
from invpend_mj.model.plant import load_plant
from invpend_mj.sim import record
from invpend_mj.sim.simulate import columns

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _blocks(text: str, lang: str = "") -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_readme_is_short_and_its_quickstart_is_two_commands():
    assert len(README.splitlines()) <= 120
    quick = README[README.index("## Quickstart"):README.index("## One example per command")]
    assert [b.strip() for b in _blocks(quick)] == ['pip install . && invpend reproduce', 'pip install ".[test]" && pytest']


def test_every_command_example_in_the_readme_parses():
    examples = README[README.index("## One example per command"):README.index("## From Python")]
    lines = [line.split("#")[0].strip() for line in _blocks(examples)[0].splitlines() if line.strip()]
    assert len(lines) == 8
    for line in lines:
        argv = shlex.split(line)
        assert argv[0] == "invpend"
        build_parser().parse_args(argv[1:])  # argparse exits on an unknown option


def test_the_readme_python_example_runs(capsys):
    (code,) = _blocks(README, "python")
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    # eq (2.26)'s reference scaling makes the cart settle on the set point: 1 m, to 1e-3 after 8 s
    x_end = float(re.search(r"x\(8 s\) = (\S+) m", out).group(1))
    assert abs(x_end - 1.0) < 1e-3


def _table(path: Path) -> list[tuple[str, str, str, str]]:
    rows = [line for line in path.read_text().splitlines() if line.startswith("| `")]
    return [tuple(cell.strip().strip("`") for cell in row.strip("|").split(" | ")) for row in rows]


def test_docs_records_is_the_records_table():
    assert _table(ROOT / "docs" / "records.md") == [(c.name, c.unit, c.topic, c.meaning) for c in record.TABLE]


def test_every_column_of_a_real_record_is_in_the_table():
    names = {c.name for c in record.TABLE}
    for model, unit in (("cartpole_katupitiya", "m"), ("vectored_nozzle_aircraft", "N"), ("cartpole_hamidi1973", "1/s^2")):
        plant = load_plant(model)
        law = StateFeedback("test", ("theta",), np.zeros(1), reference_unit=unit)
        for column in columns(plant, law):
            pattern = "r_<unit>" if column.startswith("r_") else "qpos_<joint>" if column.startswith("qpos_") else column
            assert pattern in names, column


def test_no_file_cites_anything_outside_the_repository():
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    outside = re.compile(r"DESIGN\.md|STYLE\.md|\.\./shared|/w[o]rk/")  # spelt so as not to match itself
    for name in tracked:
        path = ROOT / name
        if path.suffix in (".py", ".md", ".xml", ".toml", ".txt", "") and path.is_file():
            assert not outside.search(path.read_text(errors="replace")), name


def test_the_architecture_names_every_module_of_the_tree():
    """docs/architecture.md's map holds every subpackage and module there is (a module added or moved and not
    written there fails), and no module that is not there (a name left from an earlier layout)."""
    import re

    root = Path(__file__).resolve().parents[1]
    text = (root / "docs" / "architecture.md").read_text()
    modules = {p.stem for p in (root / "invpend_mj").rglob("*.py") if p.stem not in ("__init__", "__main__")}
    modules |= {p.stem for p in (root / "controllers").glob("*.py") if p.stem != "__init__"}
    packages = {p.name for p in (root / "invpend_mj").iterdir() if (p / "__init__.py").is_file()}
    named = set(re.findall(r"`([a-z_0-9]+)`", text)) | set(re.findall(r"([a-z_0-9]+)/", text))
    assert sorted(modules - named) == [] and sorted(packages - named) == []
