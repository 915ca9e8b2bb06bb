"""report.md and a self-contained report.html from a reproduction's claims, figures and videos."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from .. import record
from . import DOCUMENTS, TITLES

VERDICT_MARK = {
    "agrees": "agrees",
    "misprint": "**misprint**",
    "approximation": "approximation",
    "not-printed": "not printed",
}


LOGS_HOWTO = (
    "One MCAP file per scenario run, a message per physics step (log time = simulation time), flat numeric "
    "fields by topic as the table below says.",
    "In Foxglove: open the file (Open local file), add a Plot panel and pick a field, e.g. /state.theta_rad.",
    "From Python: invpend_mj.mcapread.read_log(PATH).topics['/state']['theta_rad'] is theta at every step, rad.",
)
"""How to open the logs (report.md and report.html say the same)."""


def _unchecked(doc: str) -> tuple[tuple[str, str, str], ...]:
    """Return a document's sentences that no claim checks: (where, the sentence, why)."""
    from ..documents import DOCUMENTS as PACKAGES

    return PACKAGES[doc].UNCHECKED


def _kind(r: dict) -> str:
    """Return a flagged claim's verdict, with a misprint's severity."""
    return f"{r['verdict']}, {r['severity']}" if r.get("severity") else r["verdict"]


def _printed(r: dict) -> str:
    """Return a claim's printed value as the document prints its digits."""
    text = r.get("printed_text")
    if text is None:
        return "—"
    return ", ".join(text) if isinstance(text, list) else str(text)


def _measured(r: dict) -> str:
    """Return a claim's MuJoCo value as shown, with its discretisation error estimate where it has one."""
    est, includes = r.get("mujoco_error_est"), r.get("mujoco_includes")
    return (
        _value(r["mujoco"]) + (f" ± {est:.2g}" if est is not None else "") + (f" (with {includes})" if includes else "")
    )


def _value(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, list):
        if v and isinstance(v[0], list):  # complex as [re, im]
            return ", ".join(f"{a:.5g}{b:+.4g}j" if b else f"{a:.5g}" for a, b in v)
        return "(" + ", ".join(_value(x) for x in v) + ")"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _rows(ctx, doc: str) -> list[dict]:
    return [dict(id=c.id, **c.as_json()) for c in ctx.claims.get(doc, [])]


def write(ctx, folder: Path) -> None:
    """Write report.md and report.html into ``folder``."""
    (folder / "report.md").write_text(markdown(ctx))
    (folder / "report.html").write_text(html_report(ctx, folder))


def markdown(ctx) -> str:
    """Return the report as Markdown (figures and videos linked)."""
    out = [
        "# invpend-mj: the documents reproduced on MuJoCo",
        "",
        "Each claim: the document's printed value, the value from the equations (analytic: exact design or "
        "linear model) and the value measured on the MuJoCo model, with the verdict computed from them "
        "(`agrees` within the printed rounding; `misprint`, graded sign-only, last-digit, significant or wrong; "
        "`approximation`: the document's own approximate method; `not printed`). A MuJoCo value from a "
        "simulation is its h -> 0 limit ± its discretisation error estimate. `results.json` holds the same "
        "with full precision.",
        "",
    ]
    for doc in sorted(ctx.claims):
        out += [
            f"## {doc}: {TITLES[doc]}",
            "",
            f"Source: `{DOCUMENTS[doc]}`",
            "",
            "| claim | quantity | unit | printed | analytic | MuJoCo | verdict | source |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in _rows(ctx, doc):
            q = r["quantity"].replace("|", "/")
            out.append(
                f"| `{r['id']}` | {q} | {r['unit']} | {_printed(r)} | {_value(r['analytic'])} | "
                f"{_measured(r)} | {VERDICT_MARK[r['verdict']]} | {r['source'].split(' ', 1)[-1]} |"
            )
        flagged = [r for r in _rows(ctx, doc) if r["verdict"] in ("misprint", "approximation")]
        if flagged:
            out += ["", "### Misprints and approximations", ""]
            out += [f"- `{r['id']}` ({_kind(r)}): {r['reason']}" for r in flagged]
        out += ["", "### Statements not checked", ""] + [
            f'- {where}: "{sentence}": {why}' for where, sentence, why in _unchecked(doc)
        ]
        notes = [r for r in _rows(ctx, doc) if r.get("note") and r["verdict"] not in ("misprint",)]
        if notes:
            out += ["", "### Notes", ""] + [f"- `{r['id']}`: {r['note']}" for r in notes]
        out += ["", "### Figures", ""]
        for path, caption in ctx.figures.get(doc, []):
            out += [f"![{Path(path).stem}]({path})", "", f"*{caption}*", ""]
        for path, caption in ctx.videos.get(doc, []):
            out += [f"- video: [{path}]({path}): {caption}"]
        out.append("")
    out += ["## Logs", "", *LOGS_HOWTO, "", "| field | unit | topic | meaning |", "|---|---|---|---|"]
    out += [f"| `{c.name}` | {c.unit} | {c.topic} | {c.meaning} |" for c in record.TABLE]
    out += ["", *(f"- [{p}]({p})" for p in ctx.logs)]
    return "\n".join(out) + "\n"


def html_report(ctx, folder: Path) -> str:
    """Return the report as one HTML page with its figures embedded (videos linked)."""
    e = html.escape
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'><title>invpend-mj report</title><style>",
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;font-size:13px;width:100%}td,th{border:1px solid #ccc;padding:3px 6px;"
        "vertical-align:top}th{background:#f0f0f0}.misprint{background:#fde2e2}.approximation{background:#fff4d6}"
        ".agrees{background:#e3f6e3}figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:13px;color:#444}"
        ".scroll{overflow-x:auto}td.num{white-space:nowrap}",
        "</style></head><body><h1>invpend-mj: the documents reproduced on MuJoCo</h1>",
        "<p>Printed value, the value from the equations (analytic) and the value measured on the MuJoCo model; "
        "the verdict is computed from them. Full precision in <code>results.json</code>.</p>",
    ]
    for doc in sorted(ctx.claims):
        parts.append(f"<h2>{e(doc)}: {e(TITLES[doc])}</h2><p>Source: <code>{e(DOCUMENTS[doc])}</code></p>")
        parts.append(
            "<div class='scroll'><table><tr><th>claim</th><th>quantity</th><th>unit</th><th>printed</th>"
            "<th>analytic</th><th>MuJoCo</th><th>verdict</th><th>source</th></tr>"
        )
        for r in _rows(ctx, doc):
            parts.append(
                f"<tr class='{r['verdict']}'><td><code>{e(r['id'])}</code></td><td>{e(r['quantity'])}</td>"
                f"<td>{e(r['unit'])}</td><td class='num'>{e(_printed(r))}</td>"
                f"<td class='num'>{e(_value(r['analytic']))}</td><td>{e(_measured(r))}</td><td>{e(r['verdict'])}</td>"
                f"<td>{e(r['source'].split(' ', 1)[-1])}</td></tr>"
            )
        parts.append("</table></div>")
        flagged = [r for r in _rows(ctx, doc) if r["verdict"] in ("misprint", "approximation")]
        if flagged:
            parts.append("<h3>Misprints and approximations</h3><ul>")
            parts += [f"<li><code>{e(r['id'])}</code> ({e(_kind(r))}): {e(r['reason'])}</li>" for r in flagged]
            parts.append("</ul>")
        parts.append("<h3>Statements not checked</h3><ul>")
        parts += [
            f"<li>{e(where)}: &ldquo;{e(sentence)}&rdquo;: {e(why)}</li>" for where, sentence, why in _unchecked(doc)
        ]
        parts.append("</ul>")
        for path, caption in ctx.figures.get(doc, []):
            data = base64.b64encode((folder / path).read_bytes()).decode()
            parts.append(
                f"<figure><img alt='{e(Path(path).stem)}' src='data:image/png;base64,{data}'>"
                f"<figcaption>{e(caption)}</figcaption></figure>"
            )
        for path, caption in ctx.videos.get(doc, []):
            parts.append(f"<p>Video: <a href='{e(path)}'>{e(path)}</a>: {e(caption)}</p>")
    parts.append("<h2>Logs</h2>" + "".join(f"<p>{e(line)}</p>" for line in LOGS_HOWTO))
    parts.append(
        "<div class='scroll'><table><tr><th>field</th><th>unit</th><th>topic</th><th>meaning</th></tr>"
        + "".join(
            f"<tr><td><code>{e(c.name)}</code></td><td>{e(c.unit)}</td><td>{e(c.topic)}</td><td>{e(c.meaning)}</td></tr>"
            for c in record.TABLE
        )
        + "</table></div>"
    )
    parts.append("<ul>" + "".join(f"<li><a href='{e(p)}'>{e(p)}</a></li>" for p in ctx.logs) + "</ul>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
