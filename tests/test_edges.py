"""Every number validated at the edge: one line naming the option, exit 2, no traceback, no file;
and nothing but that line on stderr (no Python warnings, no library chatter)."""

import json
import os
import subprocess
import sys

import pytest
from conftest import run_cli
from mcap.writer import Writer

from invpend_mj.app.cli import main

CART = "cartpole_katupitiya"


@pytest.mark.parametrize("args, named", [
    (["design", CART, "--controller", "lqr", "--q", "theta=nan"], "--q"),
    (["design", CART, "--controller", "lqr", "--q", "theta=inf"], "--q"),
    (["design", CART, "--controller", "lqr", "--q", "theta=1,theta=2"], "--q"),
    (["design", CART, "--controller", "lqr", "--r", "nan"], "--r"),
    (["design", CART, "--controller", "lqr", "--r", "0"], "--r"),
    (["design", CART, "--controller", "pole-placement", "--poles", "-1e308,-2,-3,-4"], "--poles"),
    (["design", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--omega-z", "1e200"], "--omega-z"),
    (["design", CART, "--controller", "root-locus-pd", "--omega-n", "0"], "--omega-n"),
    (["design", CART, "--controller", "root-locus-pid", "--omega-n", "-3"], "--omega-n"),
    (["design", CART, "--controller", "three-state", "--xi", "nan"], "--xi"),
    (["design", CART, "--controller", "lqr", "--theta0-deg", "nan"], "--theta0-deg"),
    (["run", CART, "--controller", "lqr", "--disturbance", "impulse:cart:1e308:1"], "--disturbance"),
    (["run", CART, "--controller", "lqr", "--noise", "theta=1e308"], "--noise"),
    (["run", CART, "--controller", "lqr", "--noise", "theta=0.1,theta=0"], "--noise"),
    (["run", CART, "--controller", "lqr", "--dt-s", "1e-300"], "--dt-s"),
    (["sweep", "roa", CART, "--controller", "lqr", "--resolution-deg", "1000"], "--resolution-deg"),
    (["sweep", "roa", CART, "--controller", "lqr", "--resolution-deg", "1e-300"], "--resolution-deg"),
])
def test_numbers_out_of_range_are_one_line_naming_the_option(args, named, tmp_path, capsys):
    out = tmp_path / "out.json"
    assert main([*args, "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("invpend: error: ") and named in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_a_pole_at_the_origin_prints_no_python_warning():
    proc = run_cli("design", CART, "--controller", "pole-placement", "--poles", "0,-2,-3,-4")
    assert proc.returncode == 0 and "Warning" not in proc.stderr, proc.stderr


def test_an_unwritable_home_adds_nothing_to_stderr(tmp_path):
    home = tmp_path / "home"  # a file: no folder can be made under it, not even by root
    home.write_text("")
    env = dict(os.environ, HOME=str(home), PYTHONWARNINGS="error")
    env.pop("MPLCONFIGDIR", None)
    proc = subprocess.run([sys.executable, "-m", "invpend_mj", "design", CART, "--controller", "root-locus-pd",
                           "--png", str(tmp_path / "rl.png")], capture_output=True, text=True, cwd=tmp_path,
                          env=env, timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert (tmp_path / "rl.png").stat().st_size > 10_000 and sorted(p.name for p in tmp_path.iterdir()) == ["home", "rl.png"]


def test_render_of_another_tools_mcap_names_the_file(tmp_path, capsys):
    path = tmp_path / "other.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        schema = w.register_schema(name="pose", encoding="jsonschema", data=b'{"type": "object"}')
        channel = w.register_channel(topic="/state", message_encoding="json", schema_id=schema)
        for i in range(3):
            w.add_message(channel, log_time=i, publish_time=i, data=json.dumps({"x": i}).encode())
        w.finish()
    assert main(["render", str(path), "--mp4", str(tmp_path / "v.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "json" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.mcap"]


def test_a_truncated_part_file_names_the_file(tmp_path, capsys):
    part = tmp_path / "run.mcap.x1.part"
    part.write_bytes(b"\x89MCAP0\r\n" + b"\x01" * 12)
    assert main(["render", str(part), "--mp4", str(tmp_path / "v.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(part) in err[0], err


def test_a_read_only_folder_names_the_target_not_a_temporary(tmp_path):
    # a read-only bind mount in a private mount namespace: read-only for root too (chmod is not)
    ro = tmp_path / "ro"
    ro.mkdir()
    command = (f"mount --bind -o ro {ro} {ro} && exec {sys.executable} -m invpend_mj reproduce --no-video "
               f"--only 002 --out {ro / 'rep'}")
    proc = subprocess.run(["unshare", "--user", "--map-user=0", "--map-group=0", "--mount", "sh", "-c", command],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == f"invpend: error: --out {ro / 'rep'}: cannot write: folder {ro} is not writable"
    assert list(ro.iterdir()) == []


def test_a_streamed_runs_memory_does_not_grow_with_its_duration(tmp_path):
    # At h = 2 us, 0.2 s and 0.8 s are 1e5 and 4e5 rows. A run that held its record would grow by at least
    # 15 float64 a row (36 MiB between the two; the loop before streaming, ~170 B a row); a streamed
    # run holds one block of rows, the twin's pending instants and the summary's running figures.
    def peak_rss_bytes(duration: str) -> float:
        proc = subprocess.Popen([sys.executable, "-m", "invpend_mj", "run", CART, "--controller", "lqr", "--quiet",
                                 "--dt-s", "2e-6", "--duration-s", duration, "--mcap", f"{duration}.mcap"],
                                cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        assert proc.returncode == 0
        return usage.ru_maxrss * 1024.0
    growth = peak_rss_bytes("0.8") - peak_rss_bytes("0.2")
    assert growth < 4 * 2**20, growth / 2**20
