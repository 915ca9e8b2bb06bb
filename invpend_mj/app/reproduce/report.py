"""report.md and a self-contained report.html from a reproduction's claims, figures and videos.

Both say the same, from the same pieces (:func:`document`): a title block with the versions, a summary
box of the verdicts, the legend, a table of contents, then per document its claims (a short label, the
document's own words, the values with their units, the verdict, and links to the figure, video and log
behind each), its misprints and approximations, notes, the sentences no claim checks, its figures and its
videos; last, how to open the logs. Prose is typeset (invpend_mj.app.reproduce.typeset); ids and file names
are not. report.md links the PNGs; report.html embeds the same figures as SVG (sharp at any zoom and in
print, no script or font fetched; hover values would need a plotting library's script in the page, and the
numbers a reader needs are in the tables) and the videos' posters, and plays ``videos/*.mp4`` in place.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from invpend_mj.app.reproduce.claims import Claim
from invpend_mj.app.reproduce.typeset import maths, number
from invpend_mj.io import files
from invpend_mj.sim import record

if TYPE_CHECKING:
    from invpend_mj.app.reproduce import Video


TITLE = "invpend-mj: the documents reproduced on MuJoCo"


LEGEND = (
    (
        "agrees",
        "the printed value equals the computed one to its own rounding (half a unit in its last digit), plus the "
        "tolerance the claim states, if any (its tolerance in results.json: a measured time's 1 ms sample, a value "
        "printed in degrees and minutes)",
    ),
    (
        "misprint",
        "it does not, and nothing in the document excuses it; graded by kind and size, with how far off it is "
        "(relative): sign-only (the magnitude agrees), last-digit (a slip in its last printed digits: at most five "
        "units of its last digit, or 1e-4 relative), significant (further, but within 10 %) or wrong "
        "(further off, or a different count of values); a value that follows from a misprinted one is shown "
        "beside it, not graded again",
    ),
    (
        "approximation",
        "it does not, and the document itself says the value comes from an approximate method (it names the "
        "method); its own simulations are not excused",
    ),
    ("not printed", "the document prints no value; the computed values stand on their own"),
)
"""The verdicts (docs/results.md), as both reports explain them."""


READING = (
    "Printed: the document's digits exactly as printed. Equations: the exact design or the linear model. "
    "MuJoCo: measured on the bundled MJCF model; a number from a simulation is its limit as the step h → 0, "
    "± its discretisation error estimate (the run repeated at 2 and 4 times its step), and says which effects "
    "its run includes.",
    "results.json holds the same numbers with full precision; a claim's id (small, under its label) is its key there.",
)
"""How to read a claim's row (both reports)."""


LOGS_HOWTO = (
    "One MCAP file per scenario run, a message per physics step (log time = simulation time), flat numeric "
    "fields by topic as the table below says.",
    "In Foxglove: open the file (Open local file), add a Plot panel and pick a field, e.g. /state.theta_rad.",
    "From Python: invpend_mj.io.mcapread.read_log(PATH).topics['/state']['theta_rad'] is theta at every step, rad.",
)
"""How to open the logs (report.md and report.html say the same)."""


VERDICT = {"agrees": "agrees", "misprint": "misprint", "approximation": "approximation", "not-printed": "not printed"}


@dataclass(frozen=True)
class Row:
    """One claim as both reports show it (prose typeset; links as (text, href))."""

    id: str
    label: str
    quantity: str
    quote: str
    where: str
    printed: str
    analytic: str
    mujoco: str
    includes: str
    verdict: str
    kind: str  # the verdict class: agrees, misprint, approximation, not-printed
    links: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Document:
    """One document's part of the report."""

    number: str
    title: str
    source: str
    rows: tuple[Row, ...]
    misprints: tuple[str, ...]  # one line each
    approximations: tuple[tuple[str, tuple[str, ...]], ...]  # (the document's method, one line per claim)
    notes: tuple[str, ...]
    unchecked: tuple[str, ...]
    figures: tuple[tuple[str, str, str, bytes], ...]  # (anchor, PNG path, caption, SVG)
    videos: tuple[tuple[str, Video], ...]  # (anchor, the video)

    @property
    def anchor(self) -> str:
        return f"doc{self.number}"

    @property
    def short(self) -> str:
        """Its number and authors (the title up to its colon)."""
        return f"{self.number}: {self.title.split(':')[0]}"

    def summary(self) -> dict[str, object]:
        """Return the summary box's numbers: claims, agree, misprints by severity, approximations, not printed."""
        kinds = [r.kind for r in self.rows]
        severities = [r.verdict.split(", ")[1] for r in self.rows if r.kind == "misprint"]
        return {
            "claims": len(kinds),
            "agree": kinds.count("agrees"),
            "misprints": ", ".join(f"{severities.count(s)} {s}" for s in dict.fromkeys(severities)) or "none",
            "approximations": kinds.count("approximation"),
            "not printed": kinds.count("not-printed"),
        }


def document(ctx, doc: str) -> Document:
    """Return a document's part of the report from the claims, figures and videos ``ctx`` gathered."""
    from invpend_mj.app.reproduce import DOCUMENTS, TITLES
    from invpend_mj.documents import DOCUMENTS as PACKAGES

    figures = {Path(f.path).stem: f for f in ctx.figures.get(doc, [])}
    videos = {v.name: v for docs in ctx.videos.values() for v in docs}
    claims: list[Claim] = ctx.claims.get(doc, [])
    rows = tuple(_row(c, figures, videos) for c in claims)
    misprints = tuple(
        f"{maths(c.label)} ({c.id}), {c.severity}: {maths(c.reason)}" for c in claims if c.verdict == "misprint"
    )
    methods: dict[str, list[str]] = {}
    for c in claims:
        if c.verdict == "approximation" and c.excuse:
            what = c.reason.removesuffix(f"; {c.excuse}")
            methods.setdefault(maths(c.excuse), []).append(f"{maths(c.label)} ({c.id}): {maths(what)}")
    notes = tuple(f"{maths(c.label)} ({c.id}): {maths(c.note)}" for c in claims if c.note and c.verdict != "misprint")
    unchecked = tuple(f'{where}: "{sentence}": {maths(why)}' for where, sentence, why in PACKAGES[doc].UNCHECKED)
    return Document(
        number=doc,
        title=TITLES[doc],
        source=DOCUMENTS[doc],
        rows=rows,
        misprints=misprints,
        approximations=tuple((m, tuple(lines)) for m, lines in methods.items()),
        notes=notes,
        unchecked=unchecked,
        figures=tuple((f"fig-{stem}", f.path, maths(f.caption), f.svg) for stem, f in figures.items()),
        videos=tuple((f"video-{v.name}", v) for v in ctx.videos.get(doc, [])),
    )


def _row(c: Claim, figures: dict, videos: dict) -> Row:
    unit = maths(c.unit)
    links: list[tuple[str, str]] = []
    if c.figure in figures:
        links.append(("figure", f"#fig-{c.figure}"))
    links += [("video", f"#video-{name}") for name in c.runs if name in videos]
    links += [("log", f"logs/{name}.mcap") for name in c.runs]
    est = f" ± {number(c.mujoco_error_est, 2)}" if c.mujoco_error_est is not None else ""
    printed = (
        None if c.printed is None else [str(p) for p in (c.printed if isinstance(c.printed, list) else [c.printed])]
    )
    digits = max([6] + [_digits(p) + 2 for p in printed or []])  # enough to show how a printed value is off
    return Row(
        id=c.id,
        label=maths(c.label),
        quantity=maths(c.quantity),
        quote=c.quote,
        where=c.source.split(" ", 1)[-1],
        printed="—" if printed is None else _with_unit(", ".join(maths(p) for p in printed), unit),
        analytic=_with_unit(_value(c.analytic, digits), unit),
        mujoco=_with_unit(_value(c.mujoco, digits) + est, unit) if c.mujoco is not None else "—",
        includes=maths(c.mujoco_includes or ""),
        verdict=VERDICT[c.verdict]
        + (f", {c.severity}" if c.severity else "")
        + (f", {_off(c.off_rel)}" if c.off_rel is not None else ""),
        kind=c.verdict,
        links=tuple(links),
    )


def _off(rel: float) -> str:
    """Return how far off a misprint or an approximation is, relative ("1.53 % off", "4.6×10⁻⁵ off")."""
    return f"{100 * rel:.3g} % off" if rel >= 1e-3 else f"{number(rel, 2)} off"


def _with_unit(value: str, unit: str) -> str:
    return value if value == "—" or unit == "1" else f"{value} {unit}"


def _digits(printed: str) -> int:
    """Return how many significant digits a printed number has ("214.2935" -> 7, "5.39e-3" -> 3, "-1.25+5j" -> 3)."""
    mantissas = re.findall(r"[0-9.]+(?=e|[-+j]|$)", printed.replace("−", "-"))
    return max((len(m.replace(".", "").lstrip("0")) for m in mantissas), default=1)


def _value(v, digits: int = 6) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, complex):
        if not v.imag:
            return number(v.real, digits - 1)
        return f"{number(v.real, digits - 1)} {'+' if v.imag >= 0 else '−'} {number(abs(v.imag), digits - 2)}j"
    if isinstance(v, (list, tuple)) or hasattr(v, "tolist"):
        items = v.tolist() if hasattr(v, "tolist") else v
        if not isinstance(items, list):
            return _value(items, digits)
        return "(" + ", ".join(_value(x, digits) for x in items) + ")"
    if isinstance(v, float):
        return number(v, digits)
    return str(v)


def figure_title(caption: str) -> str:
    """Return a figure's title for the contents: its caption up to the first colon or full stop."""
    head = re.split(r": |\. ", caption, maxsplit=1)[0]
    return head if len(head) <= 80 else head[:77].rstrip() + "…"


def versions_line() -> str:
    v = files.versions()
    return f"invpend-mj {v['invpend_mj']} · MuJoCo {v['mujoco']} · python-control {v['control']} · NumPy {v['numpy']}"


SUMMARY_HEAD = ("document", "claims", "agree", "misprints", "approximations", "not printed")


def markdown(docs: list[Document], logs: list[str]) -> str:
    """Return the report as Markdown (figures and videos linked)."""
    cell = lambda text: text.replace("|", "\\|")
    out = [f"# {TITLE}", "", versions_line(), "", "## Summary", ""]
    out += ["| " + " | ".join(SUMMARY_HEAD) + " |", "|" + "---|" * len(SUMMARY_HEAD)]
    for d in docs:
        s = d.summary()
        out.append(f"| [{d.short}](#{d.anchor}) | " + " | ".join(str(s[k]) for k in SUMMARY_HEAD[1:]) + " |")
    out += ["", "Verdicts:", ""] + [f"- **{name}**: {meaning}" for name, meaning in LEGEND]
    out += ["", *READING, "", "## Contents", ""]
    for d in docs:
        out.append(f"- [{d.number}: {d.title}](#{d.anchor})")
        out.append(f"  - [claims](#{d.anchor}-claims)")
        out += [f"  - [{figure_title(caption)}](#{anchor})" for anchor, _, caption, _ in d.figures]
        out += [f"  - [video: {maths(v.caption)}](#{anchor})" for anchor, v in d.videos]
    out += ["- [logs](#logs)", ""]
    for d in docs:
        out += [f'<a id="{d.anchor}"></a>', "", f"## {d.number}: {d.title}", "", f"Source: `{d.source}`", ""]
        out += [f'<a id="{d.anchor}-claims"></a>', "", "### Claims", ""]
        out += ["| claim | printed | equations | MuJoCo | verdict | behind it |", "|---|---|---|---|---|---|"]
        for r in d.rows:
            first = f"**{r.label}**: {r.quantity}<br>“{r.quote}” ({r.where})<br>`{r.id}`"
            mj = r.mujoco + (f"<br>with {r.includes}" if r.includes else "")
            links = ", ".join(f"[{text}]({href})" for text, href in r.links) or "—"
            out.append(
                "| " + " | ".join(cell(x) for x in (first, r.printed, r.analytic, mj, r.verdict)) + f" | {links} |"
            )
        out += _md_list("Misprints", d.misprints)
        if d.approximations:
            out += ["", "### Approximations"]
        for method, lines in d.approximations:
            out += ["", f"The document's own method: {method}.", "", *(f"- {line}" for line in lines)]
        out += _md_list("Notes", d.notes) + _md_list("Statements not checked", d.unchecked)
        out += ["", "### Figures", ""]
        for anchor, path, caption, _ in d.figures:
            out += [f'<a id="{anchor}"></a>', "", f"![{Path(path).stem}]({path})", "", f"*{caption}*", ""]
        for anchor, v in d.videos:
            out += [f'<a id="{anchor}"></a>', "", f"- video: [{v.path}]({v.path}): {maths(v.caption)}"]
        out.append("")
    out += ['<a id="logs"></a>', "", "## Logs", "", *LOGS_HOWTO, "", "| field | unit | topic | meaning |"]
    out += ["|---|---|---|---|"] + [f"| `{c.name}` | {c.unit} | {c.topic} | {c.meaning} |" for c in record.TABLE]
    out += ["", *(f"- [{p}]({p})" for p in logs)]
    return "\n".join(out) + "\n"


def _md_list(title: str, lines: tuple[str, ...]) -> list[str]:
    return ["", f"### {title}", "", *(f"- {line}" for line in lines)] if lines else []
