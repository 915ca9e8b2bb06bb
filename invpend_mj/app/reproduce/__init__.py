"""``invpend reproduce``: every document's numbers, tables and figures, checked on MuJoCo.

Writes into DIR (default ``./invpend-report``): ``results.json`` (docs/results.md),
``report.md`` and a self-contained ``report.html``, ``figures/*.png``, ``logs/*.mcap`` (one
per scenario run) and ``videos/*.mp4`` (headline scenarios, unless ``--no-video``). The
report is built in a temporary folder (beside a new DIR, inside an existing one) and moved into
place when complete. results.json lists every other file the report wrote (its ``manifest``: path,
size, SHA-256). DIR must be new, empty, or hold only an earlier report: its results.json and the
files its manifest lists, unchanged, which are replaced; a folder with anything else in it (a file
the manifest does not list or that changed since) is refused, naming it, and left untouched.

Each document's ``claims`` module (``invpend_mj.app.reproduce.doc000.claims``, ...) runs its scenarios
through a :class:`Context` and adds its claims and figures.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from invpend_mj import interrupts
from invpend_mj.analysis import convergence
from invpend_mj.app import scenario
from invpend_mj.app.progress import Progress
from invpend_mj.app.reproduce.claims import Claim
from invpend_mj.errors import InputError
from invpend_mj.io import files, plots
from invpend_mj.io.files import manifest, naming, strangers, temporary_beside, to_jsonable

if TYPE_CHECKING:
    from matplotlib.figure import Figure

DOCUMENTS = {"000": "000_d482e6076fd8546b.txt", "001": "001_2b71566d0b29e135.txt", "002": "002_48d7415e9a048277.txt"}
TITLES = {
    "000": "Lazar & Pástor: inverted pendulum with aircraft properties (vectored nozzle)",
    "001": "Hamidi-Hashemi (1973): three-state feedback of a cart-pendulum",
    "002": "Katupitiya: root locus, pole placement, reference scaling, integral action",
}


STEP = 2.5e-4
"""The physics step of a document's converged run, s (unless the run names a finer one): the run reported
(logged, drawn); it is repeated at 2 and 4 times its step for its numbers' discretisation error
(invpend_mj.analysis.convergence)."""


@dataclass(frozen=True)
class Drawn:
    """A figure of the report: its PNG (``figures/NAME.png``, for report.md), caption and SVG (for report.html)."""

    path: str
    caption: str
    svg: bytes


@dataclass(frozen=True)
class Video:
    """A scenario's video, ``videos/NAME.mp4``: its caption, and the time of the frame that is its poster, s."""

    name: str
    caption: str
    poster_s: float

    @property
    def path(self) -> str:
        return f"videos/{self.name}.mp4"


@dataclass
class Context:
    """Where a reproduction writes, and what it has gathered so far."""

    out: Path
    video: bool
    progress: Callable[[float], None]
    claims: dict[str, list[Claim]] = field(default_factory=dict)
    figures: dict[str, list[Drawn]] = field(default_factory=dict)
    videos: dict[str, list[Video]] = field(default_factory=dict)
    logs: list[str] = field(default_factory=list)
    coarser: dict[int, tuple[float, scenario.Outcome, scenario.Outcome, scenario.Outcome]] = field(default_factory=dict)
    includes: dict[int, str] = field(default_factory=dict)
    names: dict[int, str] = field(default_factory=dict)

    def run(
        self,
        doc: str,
        name: str,
        sc: scenario.Scenario,
        *,
        video: str | None = None,
        with_twin: bool = True,
        step: float | None = STEP,
        control_period: float | None = None,
    ) -> scenario.Outcome:
        """Execute a scenario, logging it to ``logs/NAME.mcap``; render ``videos/NAME.mp4`` if ``video`` (a caption).

        ``step``: the document's continuous law, run at this step with the law at every step (or every
        ``control_period`` s: a sampled law, such as one fed by an estimator), and again at 2 and 4 times it for
        :meth:`mujoco`'s estimates; None: the scenario as given (its model's step).
        """
        path = self.out / "logs" / f"{name}.mcap"
        if step is not None:
            sc = replace(sc, timestep=step, config=replace(sc.config, control_period=control_period))
        outcome = scenario.execute(sc, mcap_path=path, with_twin=with_twin)
        if step is not None:
            two, four = (scenario.execute(replace(sc, timestep=k * step), with_twin=False) for k in (2, 4))
            self.coarser[id(outcome)] = (step, outcome, two, four)
            self.includes[id(outcome)] = scenario.effects(sc, outcome.plant)
        self.logs.append(f"logs/{name}.mcap")
        self.names[id(outcome)] = name
        if video is not None and self.video:
            from invpend_mj.io.video import write_mp4

            columns = {c: outcome.result[c] for c in outcome.result.columns}
            write_mp4(outcome.plant, columns, self.out / "videos" / f"{name}.mp4")
            t, theta = outcome.result["t_s"], outcome.result["theta_rad"]
            # its poster: the frame of the largest angle (a frame before the last: the video ends on its last frame)
            poster = min(float(t[int(np.argmax(np.abs(theta)))]), float(t[-1]) - 0.1)
            self.videos.setdefault(doc, []).append(Video(name, video, poster))
        return outcome

    def mujoco(self, run, value: Callable[..., object], *, converges: bool = True) -> dict:
        """Return a claim's ``mujoco``, ``mujoco_error_est``, ``mujoco_includes`` and ``runs``.

        ``value`` of a converged run (or of a tuple of converged runs of one step, given as as many arguments),
        extrapolated to h -> 0 from the run and its repeats at 2 and 4 times its step
        (``convergence.extrapolate``; a time is read between the samples, invpend_mj.sim.metrics; not ``converges``: a
        number of a quantised loop, given at h with its spread, ``convergence.spread``); what the runs include
        beyond the linear model (``scenario.effects``).
        """
        runs = run if isinstance(run, tuple) else (run,)
        levels = [self.coarser[id(r)] for r in runs]
        h = levels[0][0]
        if any(lv[0] != h for lv in levels):
            raise ValueError("the runs of one number must share their step")
        v_h, v_2h, v_4h = (value(*(lv[i] for lv in levels)) for i in (1, 2, 3))
        v, est = (
            convergence.extrapolate(v_h, v_2h, v_4h) if converges else convergence.spread(v_h, v_2h, v_4h)  # type: ignore[arg-type]
        )
        includes = " | ".join(dict.fromkeys(self.includes[id(r)] for r in runs))
        names = tuple(self.names[id(r)] for r in runs)
        return {"mujoco": v, "mujoco_error_est": est, "mujoco_includes": includes, "runs": names}

    def figure(self, doc: str, name: str, caption: str, build: Callable[[], Figure]) -> None:
        """Write ``figures/NAME.png``, the Figure ``build()`` returns, and file it under ``doc`` with its caption
        and its SVG (what report.html shows)."""
        fig = build()
        plots.save(fig, self.out / "figures" / f"{name}.png")
        self.figures.setdefault(doc, []).append(Drawn(f"figures/{name}.png", caption, plots.svg(fig)))

    def claim(self, doc: str, claim: Claim) -> Claim:
        self.claims.setdefault(doc, []).append(claim)
        return claim

    def claimer(self, doc: str, source: str, quotes: dict[str, str]) -> Callable[..., Claim]:
        """Return ``c(where=..., **fields)``, which files a claim of document ``doc``: its source is the
        document's file ``source`` at ``where``, its quote ``quotes[where]`` (the document's own words)."""

        def c(*, where: str, **kw) -> Claim:
            return self.claim(doc, Claim(source=f"{source} {where}", quote=quotes[where], **kw))

        return c


def results(ctx: Context) -> dict:
    """Return results.json's content (docs/results.md): schema, versions, claims by id."""
    claims = {c.id: c.as_json() for doc in sorted(ctx.claims) for c in ctx.claims[doc]}
    return {"schema": "invpend-mj/results/2", "versions": files.versions(), "claims": claims}


MANIFEST = "manifest"
"""results.json's key for what the report wrote beside it: each file's relative path, size and SHA-256
(``files.manifest``; docs/results.md). Only those files, unchanged, are replaced by a later report."""
RESULTS = "results.json"


def _strangers(out: Path, *, besides: tuple[str, ...] = ()) -> list[str]:
    """Return what in folder ``out`` (but its entries ``besides``) an earlier report did not write, as it
    wrote it (empty: ``out`` is empty, or holds an earlier report and nothing else).

    An earlier report is known by its results.json (schema ``invpend-mj/results/...``) and the manifest
    in it; without them, everything in the folder is the user's.
    """
    entries = [e.name for e in sorted(out.iterdir()) if e.name not in besides]
    listed = _earlier_manifest(out / RESULTS) if entries else []
    if listed is None:
        return entries
    return [s for s in strangers(out, listed, besides=(RESULTS,)) if s.split("/")[0] not in besides]


def _is_report(path: Path) -> bool:
    """Return True if ``path`` is a results.json of invpend reproduce (its schema)."""
    try:
        return str(json.loads(path.read_text())["schema"]).startswith("invpend-mj/results/")
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _earlier_manifest(path: Path) -> list[dict[str, str | int]] | None:
    """Return the manifest of an earlier report's results.json at ``path`` (None: not one, or without one)."""
    if path.is_symlink() or not path.is_file():
        return None
    try:
        listed = json.loads(path.read_text())[MANIFEST]
        if not _is_report(path) or not all(
            isinstance(e["path"], str) and isinstance(e["bytes"], int) and isinstance(e["sha256"], str) for e in listed
        ):
            return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return listed


def _refuse(given: Path, found: list[str], why: str) -> InputError:
    shown = ", ".join(found[:5]) + (f" and {len(found) - 5} more" if len(found) > 5 else "")
    return InputError(
        f"--out {given}: the folder holds files that invpend reproduce did not write, or that changed since "
        f"({shown}){why}; give a new or empty folder, or one that holds only an earlier report"
    )


BUILD = "invpend-build."
"""Prefix of the build folder of a report made into an existing folder (inside it, hidden)."""


def _target(out: str | Path) -> Path:
    """Check ``--out`` before anything runs; return the folder to write (a symbolic link's target)."""
    given = Path(out)
    out = Path(os.path.realpath(given))
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {given}: exists and is not a folder")
    folder = out if out.exists() else out.parent
    if not folder.is_dir():
        raise InputError(f"--out {given}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"--out {given}: cannot write: folder {folder} is not writable")
    if out.exists() and (found := _strangers(out)):
        unlisted = RESULTS in found and _is_report(out / RESULTS)  # a report of a version without a manifest
        raise _refuse(
            given, found, "; its results.json lists no files it wrote (an earlier version's)" if unlisted else ""
        )
    return out


def _install(work: Path, out: Path, given: Path) -> None:
    """Put the finished report of ``work`` at ``out``: a rename for a new folder; for an existing one, the
    earlier report's files (its manifest's, checked again now) replaced by the new ones, the folder kept."""
    with interrupts.deferred():
        if work.parent != out:
            work.rename(out)
            return
        found = _strangers(out, besides=(work.name,))
        if found:
            raise _refuse(given, found, " (they came while the report was made; it was not installed)")
        trash = Path(tempfile.mkdtemp(prefix=f".{BUILD}", suffix=".old.part", dir=out))
        for e in out.iterdir():
            if e not in (work, trash):
                e.rename(trash / e.name)
        for e in work.iterdir():
            e.rename(out / e.name)
        work.rmdir()
        shutil.rmtree(trash)


def reproduce(
    out: str | Path = "invpend-report", *, video: bool = True, quiet: bool = False, only: str | None = None
) -> Path:
    """Reproduce the documents (all, or ``only`` "000", "001" or "002") into ``out``; return its path.

    ``out`` is a new folder, an empty one, or one holding only an earlier report (the files its
    manifest lists, replaced); any other folder is refused before anything runs, and nothing in it is touched.
    """
    from importlib import import_module

    from invpend_mj.app.reproduce import html, report
    from invpend_mj.documents import DOCUMENTS

    modules = {n: import_module(f"{__name__}.doc{n}.claims") for n in DOCUMENTS}  # each document's claims, beside
    if only is not None and only not in modules:
        raise InputError(f"--only {only}: expected one of {', '.join(modules)}")
    given = Path(out)
    out = _target(given)
    if video:  # say now, not after the runs, that no video can be made
        from invpend_mj.io.frames import RenderError, probe

        try:
            probe()
        except RenderError as exc:
            raise RenderError(f"{exc}; or reproduce without videos: --no-video") from None
    work = None
    try:
        work = temporary_beside(out / BUILD.rstrip(".") if out.exists() else out, folder=True)
        for sub in ("figures", "logs", "videos"):
            (work / sub).mkdir()
        chosen = [only] if only else list(modules)
        bar = Progress("reproduce", quiet=quiet)
        ctx = Context(work, video, bar)
        for i, doc in enumerate(chosen):

            def share(f: float, i: int = i) -> None:  # this document's share of the bar
                bar((i + f) / len(chosen))

            ctx.progress = share
            modules[doc].reproduce(ctx)
            bar((i + 1) / len(chosen))
        bar.close()
        docs = [report.document(ctx, doc) for doc in sorted(ctx.claims)]
        (work / "report.md").write_text(report.markdown(docs, ctx.logs))
        (work / "report.html").write_text(html.html_report(docs, ctx.logs, work))
        if not ctx.videos:
            (work / "videos").rmdir()
        listed = {MANIFEST: manifest(work)}  # every file of the report but results.json itself
        text = json.dumps(to_jsonable({**results(ctx), **listed}), indent=2, allow_nan=False) + "\n"
        (work / RESULTS).write_text(text)
        _install(work, out, given)
    except OSError as exc:  # name the file as the user will look for it: inside DIR, not the build folder
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
        name = str(exc.filename or out)
        raise naming(exc, Path(name.replace(str(work), str(given)) if work is not None else given)) from None
    except BaseException as exc:
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
        if isinstance(exc, interrupts.Interrupted):  # a run's log was in the build folder, gone with it
            exc.log = exc.sim_time = None
        raise
    return given
