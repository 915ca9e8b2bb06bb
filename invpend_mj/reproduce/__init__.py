"""``invpend reproduce``: every document's numbers, tables and figures, checked on MuJoCo.

Writes into DIR (default ``./invpend-report``): ``results.json`` (DESIGN.md's schema),
``report.md`` and a self-contained ``report.html``, ``figures/*.png``, ``logs/*.mcap`` (one
per scenario run) and ``videos/*.mp4`` (headline scenarios, unless ``--no-video``). The
report is built in a temporary folder beside DIR and moved into place when complete.

One module per document (``seed000``, ``seed001``, ``seed002``): each runs its scenarios
through a :class:`Context` and adds its claims and figures.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .. import scenario
from ..errors import InputError
from ..files import naming, temporary_beside, to_jsonable
from ..progress import Progress
from .claims import Claim

DOCUMENTS = {"000": "000_d482e6076fd8546b.txt", "001": "001_2b71566d0b29e135.txt", "002": "002_48d7415e9a048277.txt"}
TITLES = {"000": "Lazar & Pástor: inverted pendulum with aircraft properties (vectored nozzle)",
          "001": "Hamidi-Hashemi (1973): three-state feedback of a cart-pendulum",
          "002": "Katupitiya: root locus, pole placement, reference scaling, integral action"}


@dataclass
class Context:
    """Where a reproduction writes, and what it has gathered so far."""

    out: Path
    video: bool
    progress: Callable[[float], None]
    claims: dict[str, list[Claim]] = field(default_factory=dict)
    figures: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    videos: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    logs: list[str] = field(default_factory=list)

    def run(self, doc: str, name: str, sc: scenario.Scenario, *, video: str | None = None,
            with_twin: bool = True) -> scenario.Outcome:
        """Execute a scenario, logging it to ``logs/NAME.mcap``; render ``videos/NAME.mp4`` if ``video`` (a caption)."""
        path = self.out / "logs" / f"{name}.mcap"
        outcome = scenario.execute(sc, mcap_path=path, with_twin=with_twin)
        self.logs.append(f"logs/{name}.mcap")
        if video is not None and self.video:
            from ..render import write_mp4

            columns = {c: outcome.result[c] for c in outcome.result.columns}
            write_mp4(outcome.plant, columns, self.out / "videos" / f"{name}.mp4")
            self.videos.setdefault(doc, []).append((f"videos/{name}.mp4", video))
        return outcome

    def figure(self, doc: str, name: str, caption: str, draw: Callable[[Path], None]) -> None:
        """Draw ``figures/NAME.png`` with ``draw(path)`` and file it under ``doc`` with its caption."""
        draw(self.out / "figures" / f"{name}.png")
        self.figures.setdefault(doc, []).append((f"figures/{name}.png", caption))

    def claim(self, doc: str, claim: Claim) -> Claim:
        self.claims.setdefault(doc, []).append(claim)
        return claim


def results(ctx: Context) -> dict:
    """Return results.json's content (DESIGN.md): schema, versions, claims by id."""
    claims = {c.id: c.as_json() for doc in sorted(ctx.claims) for c in ctx.claims[doc]}
    return {"schema": "invpend-mj/results/1", "versions": scenario.versions(), "claims": claims}


def reproduce(out: str | Path = "invpend-report", *, video: bool = True, quiet: bool = False,
              only: str | None = None) -> Path:
    """Reproduce the documents (all, or ``only`` "000", "001" or "002") into ``out``; return its path."""
    from . import report, seed000, seed001, seed002

    modules = {"000": seed000, "001": seed001, "002": seed002}
    if only is not None and only not in modules:
        raise InputError(f"--only {only}: expected one of {', '.join(modules)}")
    out = Path(out)
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"--out {out}: folder {parent} does not exist")
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    if video:  # say now, not after the runs, that no video can be made
        from ..render import RenderError, probe

        try:
            probe()
        except RenderError as exc:
            raise RenderError(f"{exc}; or reproduce without videos: --no-video") from None
    work = temporary_beside(out, folder=True)
    try:
        for sub in ("figures", "logs", "videos"):
            (work / sub).mkdir()
        chosen = [only] if only else list(modules)
        bar = Progress("reproduce", quiet=quiet)
        ctx = Context(work, video, bar)
        for i, doc in enumerate(chosen):
            ctx.progress = lambda f, i=i: bar((i + f) / len(chosen))  # this document's share of the bar
            modules[doc].reproduce(ctx)
            bar((i + 1) / len(chosen))
        bar.close()
        text = json.dumps(to_jsonable(results(ctx)), indent=2, allow_nan=False) + "\n"
        (work / "results.json").write_text(text)
        report.write(ctx, work)
        if not ctx.videos:
            (work / "videos").rmdir()
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=parent))
            out.rename(old / out.name)
            work.rename(out)
            shutil.rmtree(old)
        else:
            work.rename(out)
    except OSError as exc:  # name the file as the user will look for it: inside DIR, not the build folder
        shutil.rmtree(work, ignore_errors=True)
        raise naming(exc, Path(str(exc.filename or work).replace(str(work), str(out)))) from None
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return out
