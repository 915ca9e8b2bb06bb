"""The user's files and signals (README "Reliability"): write only what is named, keep what is not ours,
end cleanly on SIGINT and SIGTERM."""

import json
import os
import re
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli, tree
from mcap.reader import make_reader

from invpend_mj.app.cli import main
from invpend_mj.io import mcapread

CLI = [sys.executable, "-m", "invpend_mj"]
RUN = ["run", "cartpole_katupitiya", "--controller", "pole-placement", "--theta0-deg", "2", "--quiet"]


# --- reproduce --out ----------------------------------------------------------------------------

def test_reproduce_refuses_a_folder_holding_a_users_files(tmp_path, capsys):
    proj = tmp_path / "proj"
    (proj / "src").mkdir(parents=True)
    (proj / "src" / "main.c").write_text("x\n")
    before = tree(tmp_path)
    assert main(["reproduce", "--no-video", "--only", "002", "--quiet", "--out", str(proj)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"--out {proj}" in err[0] and "src" in err[0], err
    assert tree(tmp_path) == before  # nothing added, nothing removed, beside it either


def _listed(folder: Path) -> dict[str, tuple[int, str]]:
    """Every file under ``folder`` but results.json, found here: relative path -> (bytes, sha256)."""
    import hashlib

    return {p.relative_to(folder).as_posix(): (p.stat().st_size, hashlib.sha256(p.read_bytes()).hexdigest())
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != "results.json"}


def test_reproduce_over_its_own_report_replaces_only_the_files_its_manifest_names(tmp_path, capsys):
    here = tmp_path / "here"
    here.mkdir()
    first = run_cli("reproduce", "--no-video", "--only", "002", "--quiet", "--out", ".", cwd=here)
    assert first.returncode == 0, first.stderr
    first_bytes = (here / "results.json").read_bytes()
    results = json.loads(first_bytes)
    assert results["schema"].startswith("invpend-mj/results/")
    manifest = {e["path"]: (e["bytes"], e["sha256"]) for e in results["manifest"]}
    assert manifest == _listed(here) and list(manifest) == sorted(manifest)  # every file it wrote, and only those
    assert {"report.md", "report.html"} <= set(manifest) and any(p.startswith("logs/") for p in manifest)
    # a user's files among the report's, and a report's file the user changed: refused, naming each, untouched
    (here / "figures" / "my_plot.png").write_bytes(b"\x89PNG mine")
    (here / "logs" / "my_experiment.mcap").write_bytes(b"\x89MCAP0\r\n mine")
    (here / "videos").mkdir()
    (here / "videos" / "holiday.mp4").write_bytes(b"mine")
    with open(here / "report.md", "a") as f:
        f.write("my notes\n")
    before = tree(tmp_path)
    assert main(["reproduce", "--no-video", "--only", "002", "--quiet", "--out", str(here)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"--out {here}" in err[0], err
    for name in ("figures/my_plot.png", "logs/my_experiment.mcap", "videos/", "report.md"):
        assert name in err[0], (name, err[0])
    assert tree(tmp_path) == before
    # without them (and with a file an earlier report wrote that this one does not): replaced, byte for byte the same
    for name in ("figures/my_plot.png", "logs/my_experiment.mcap", "videos/holiday.mp4"):
        (here / name).unlink()
    (here / "videos").rmdir()
    (here / "report.md").write_bytes((here / "report.md").read_bytes().removesuffix(b"my notes\n"))
    (here / "figures" / "old.png").write_bytes(b"an earlier report's figure")
    size, digest = _listed(here / "figures")["old.png"]
    old = {"path": "figures/old.png", "bytes": size, "sha256": digest}
    earlier = dict(results, manifest=sorted([*results["manifest"], old], key=lambda e: e["path"]))
    (here / "results.json").write_text(json.dumps(earlier, indent=2) + "\n")
    again = run_cli("reproduce", "--no-video", "--only", "002", "--quiet", "--out", ".", cwd=here)
    assert again.returncode == 0, again.stderr
    assert not (here / "figures" / "old.png").exists()  # the earlier report's own file, replaced
    assert (here / "results.json").read_bytes() == first_bytes  # the same results, byte for byte
    assert sorted(p.name for p in here.iterdir()) == ["figures", "logs", "report.html", "report.md", "results.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["here"]  # no temporary folder left beside it


# --- what a path is: links, FIFOs, stdout ----------------------------------------------------------

def test_json_through_a_symlink_writes_its_target_and_keeps_the_link(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old\n")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert main(["validate", "cartpole_katupitiya", "--json", str(link)]) == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text())["params"]["M_kg"] == 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def _read_fifo(path: Path, into: list) -> threading.Thread:
    def read():
        with open(path, "rb") as f:
            into.append(f.read())
    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    return thread


@pytest.mark.parametrize("option", ["--json", "--mcap"])
def test_a_fifo_is_written_in_place_not_replaced(option, tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = _read_fifo(fifo, got)
    args = ["validate", "cartpole_katupitiya", "--json", str(fifo)] if option == "--json" else \
        [*RUN, "--duration-s", "2", "--mcap", str(fifo)]
    assert main(args) == 0
    reader.join(30)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]
    if option == "--json":
        assert json.loads(got[0])["params"]["l_m"] == 0.5
    else:
        import io
        summary = make_reader(io.BytesIO(got[0])).get_summary()
        assert summary.statistics.channel_message_counts[1] == 2001


def test_a_link_to_the_processs_stdout_stays_a_link(tmp_path):
    link = tmp_path / "out.json"
    link.symlink_to("/proc/self/fd/1")
    proc = run_cli("validate", "cartpole_katupitiya", "--json", str(link), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and os.readlink(link) == "/proc/self/fd/1"
    assert '"max_rel_diff_A"' in proc.stdout


def test_json_dash_is_stdout_and_only_json(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*RUN, "--duration-s", "1", "--json", "-"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out)["duration_s"] == 1.0  # stdout is the JSON alone
    assert list(tmp_path.iterdir()) == []  # no file named "-"


def test_two_outputs_on_one_path_are_refused(tmp_path, capsys):
    path = tmp_path / "same"
    assert main([*RUN, "--duration-s", "1", "--mcap", str(path), "--json", str(path)]) == 2
    err = capsys.readouterr().err
    assert "--mcap and --json name the same file" in err
    assert list(tmp_path.iterdir()) == []


def _model_copy(tmp_path: Path) -> Path:
    from invpend_mj.model.bundled import model_path

    model = tmp_path / "mine.xml"
    model.write_bytes(model_path("cartpole_katupitiya").read_bytes())
    return model


def test_an_output_that_names_an_input_is_refused_by_path_link_or_inode(tmp_path, capsys):
    log = tmp_path / "good.mcap"
    assert main([*RUN, "--duration-s", "0.5", "--mcap", str(log)]) == 0
    model = _model_copy(tmp_path)
    for src in (log, model):
        (tmp_path / f"link-{src.name}").symlink_to(src.name)  # relative: through the link's own folder
        os.link(src, tmp_path / f"hard-{src.name}")
    (tmp_path / "sub").mkdir()
    before = tree(tmp_path)
    grid = ["sweep", "grid", str(model), "--controller", "lqr", "--vary", "theta0_deg=1:2:2", "--quiet", "--out"]
    cases = [
        (["render", str(log), "--mp4"], [log, "link-good.mcap", "hard-good.mcap", "sub/../good.mcap"], "LOG"),
        (["render", "link-good.mcap", "--mp4"], [log, "hard-good.mcap"], "LOG"),
        (["validate", str(model), "--json"], [model, "link-mine.xml", "hard-mine.xml"], "MODEL"),
        (["design", "hard-mine.xml", "--controller", "pole-placement", "--png"], [model], "MODEL"),
        ([*RUN[:1], str(model), *RUN[2:], "--duration-s", "0.1", "--mcap"], ["link-mine.xml"], "MODEL"),
        ([*RUN[:1], str(model), *RUN[2:], "--duration-s", "0.1", "--json"], ["hard-mine.xml"], "MODEL"),
        ([*RUN[:1], str(model), *RUN[2:], "--duration-s", "0.1", "--mp4"], [model], "MODEL"),
        (["sweep", "roa", str(model), "--controller", "lqr", "--quiet", "--png"], ["link-mine.xml"], "MODEL"),
        (grid, ["hard-mine.xml"], "MODEL"),
    ]
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        for args, outputs, what in cases:
            for out in outputs:
                code = main([*args, str(out)])
                err = capsys.readouterr().err.strip().splitlines()
                assert code == 2 and len(err) == 1, (args, out, err)
                assert f"{args[-1]} {out}" in err[0] and f"is the same file as the {what} " in err[0], err[0]
                assert tree(tmp_path) == before, (args, out)  # nothing written, the input whole
    finally:
        os.chdir(cwd)


def test_a_bundled_models_own_file_is_an_input_too(tmp_path, capsys):
    from invpend_mj.model.bundled import model_path

    path = model_path("cartpole_katupitiya")
    before = path.read_bytes()
    assert main(["validate", "cartpole_katupitiya", "--json", str(path)]) == 2
    assert "the same file as the MODEL cartpole_katupitiya this command reads" in capsys.readouterr().err
    assert path.read_bytes() == before


def test_concurrent_runs_to_one_log_leave_a_complete_file(tmp_path):
    path = tmp_path / "same.mcap"
    # two different runs (80 s and 60 s, overlapping), so that interleaved writes could not pass for either
    procs = [subprocess.Popen([*CLI, *RUN, "--duration-s", duration, "--mcap", str(path)], cwd=tmp_path,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for duration in ("80", "60")]
    results = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], results
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.channel_message_counts[1] in (60_001, 80_001)
    log = mcapread.read_log(path)  # the whole file, complete and self-consistent
    assert log.complete and len(log.topics["/state"]["t_s"]) == summary.statistics.channel_message_counts[1]
    assert [p.name for p in tmp_path.iterdir()] == ["same.mcap"]


# --- signals ------------------------------------------------------------------------------------------

def _wait_for(predicate, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def _interrupt(args: list[str], cwd: Path, *, ready, sig: signal.Signals, settle: float) -> tuple[int, str]:
    """Start ``invpend ARGS``, send ``sig`` ``settle`` s after ``ready()`` holds; return its status and stderr."""
    proc = subprocess.Popen([*CLI, *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(ready)
        time.sleep(settle)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    return proc.returncode, err


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_during_a_logged_run_finishes_its_log_at_the_named_path(sig, status, tmp_path):
    path = tmp_path / "run.mcap"
    code, err = _interrupt([*RUN, "--duration-s", "2000", "--mcap", str(path)], tmp_path,
                           ready=lambda: any(tmp_path.glob("run.mcap*.part")), sig=sig, settle=3.0)
    assert code == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    m = re.fullmatch(rf"invpend: interrupted \({sig.name}\) at t = (\S+) s; log finished as (\S+)", lines[0])
    assert m, lines[0]
    assert Path(m.group(2)) == path and [p.name for p in tmp_path.iterdir()] == ["run.mcap"]  # no .part left
    with open(path, "rb") as f:  # a finished MCAP: the standard reader, through its summary and footer
        reader = make_reader(f)
        summary = reader.get_summary()
        t = np.array([m.log_time for _, _, m in reader.iter_messages(topics=["/state"])]) * 1e-9
        meta = {r.name: dict(r.metadata) for r in reader.iter_metadata()}
    # every row up to the interruption, contiguous from t = 0 at h = 1 ms, the last at the time printed
    assert len(t) > 3000 and np.allclose(t, np.arange(len(t)) * 1e-3, rtol=0, atol=1e-12)
    assert abs(t[-1] - float(m.group(1))) <= 1e-3
    assert summary.statistics.channel_message_counts[1] == len(t)
    assert json.loads(meta["interrupted"]["interrupted_at_s"]) == pytest.approx(t[-1], abs=1e-12)
    assert meta["interrupted"]["signal"] == sig.name and meta["run"]["controller"] == "pole-placement"
    log = mcapread.read_log(path)
    assert log.complete and len(log.topics["/control"]["u_cmd_N"]) == len(t)


def test_sigterm_during_reproduce_leaves_nothing(tmp_path):
    # SIGTERM once its build folder exists: it is under way
    code, err = _interrupt(["reproduce", "--no-video", "--only", "000", "--out", "rep"], tmp_path,
                           ready=lambda: any(tmp_path.iterdir()), sig=signal.SIGTERM, settle=1.0)
    assert code == 143, err
    last = err.strip().splitlines()[-1]
    assert last == "invpend: interrupted (SIGTERM); no partial file left" and "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == []


def test_sigint_during_render_leaves_no_video(tmp_path):
    log = tmp_path / "l.mcap"
    assert main([*RUN, "--duration-s", "30", "--mcap", str(log)]) == 0
    code, err = _interrupt(["render", str(log), "--mp4", "v.mp4", "--quiet"], tmp_path,
                           ready=lambda: any(p.name != "l.mcap" for p in tmp_path.iterdir()), sig=signal.SIGINT,
                           settle=0.5)
    assert code == 130, err
    assert err.strip() == "invpend: interrupted (SIGINT); no partial file left", err
    assert [p.name for p in tmp_path.iterdir()] == ["l.mcap"]
