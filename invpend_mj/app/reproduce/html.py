"""report.html: the report (invpend_mj.app.reproduce.report's pieces) as one page with its figures and video posters
embedded, its one stylesheet (light and dark, tables that scroll, cards on a phone, print).
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

from invpend_mj.app.reproduce.report import (
    LEGEND,
    LOGS_HOWTO,
    READING,
    SUMMARY_HEAD,
    TITLE,
    Document,
    figure_title,
    versions_line,
)
from invpend_mj.app.reproduce.typeset import maths
from invpend_mj.sim import record

STYLE = """
:root{color-scheme:light dark;--fg:#1d1d1f;--bg:#fff;--muted:#555;--line:#d0d0d0;--head:#f2f2f2;
--agrees:#e3f6e3;--misprint:#fde2e2;--approximation:#fff4d6;--link:#0b57d0}
@media (prefers-color-scheme:dark){:root{--fg:#e6e6e6;--bg:#17181a;--muted:#aaa;--line:#444;--head:#26282b;
--agrees:#1f3a24;--misprint:#4a2326;--approximation:#463a1c;--link:#8ab4f8}}
body{font:16px/1.5 system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;max-width:1100px;
margin:0 auto;padding:1em;color:var(--fg);background:var(--bg);overflow-wrap:break-word}
a{color:var(--link)}h1{font-size:1.7em;margin-bottom:.2em}h2{border-bottom:1px solid var(--line);margin-top:2em}
.versions{color:var(--muted);margin-top:0}
.box{border:1px solid var(--line);border-radius:6px;padding:.5em 1em;margin:1em 0;background:var(--head)}
.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;font-size:14px;width:100%}
td,th{border:1px solid var(--line);padding:4px 6px;vertical-align:top;text-align:left}th{background:var(--head)}
td.num{font-variant-numeric:tabular-nums}.n{white-space:nowrap}
tr.misprint td.verdict{background:var(--misprint)}tr.approximation td.verdict{background:var(--approximation)}
tr.agrees td.verdict{background:var(--agrees)}td.verdict{min-width:6.5em}
.label{font-weight:600}.quantity{font-size:13px}.quote{font-style:italic;font-size:13px;color:var(--muted)}
.id,.includes{font-size:11px;color:var(--muted)}.id{font-family:ui-monospace,monospace;word-break:break-all}
figure{margin:1.5em 0}figure img{max-width:100%;height:auto;background:#fff;border-radius:4px}
figcaption{font-size:14px;color:var(--muted)}video{max-width:100%;height:auto;background:#000}
@media (max-width:700px){table.claims,table.claims tbody,table.claims tr,table.claims td{display:block;width:auto}
table.claims tr:first-child{display:none}table.claims tr{border:1px solid var(--line);margin:.6em 0}
table.claims td{border:none;border-top:1px solid var(--line)}
table.claims td[data-h]::before{content:attr(data-h) ": ";font-weight:600}}
@media print{body{max-width:none;font-size:11pt}nav.toc,video{display:none}.scroll{overflow:visible}
section.document{break-before:page}tr,figure{break-inside:avoid}a{color:inherit;text-decoration:none}}
"""
"""The page's one stylesheet: light and dark, tables that scroll in their box (cards on a phone), print."""


def html_report(docs: list[Document], logs: list[str], folder: Path) -> str:
    """Return the report as one HTML page with its figures and video posters embedded (videos played in place)."""
    from invpend_mj.io.video import mp4_duration_s, poster_png

    e = html.escape
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'><link rel='icon' href='data:,'>"
        f"<title>{e(TITLE)}</title><style>{STYLE}</style></head><body>",
        f"<header><h1>{e(TITLE)}</h1><p class='versions'>{e(versions_line())}</p></header>",
        "<section class='box' id='summary'><h2 style='margin-top:0;border:0'>Summary</h2><div class='scroll'><table>"
        + "<tr>"
        + "".join(f"<th>{e(h)}</th>" for h in SUMMARY_HEAD)
        + "</tr>",
    ]
    for d in docs:
        s = d.summary()
        parts.append(
            f"<tr><td><a href='#{d.anchor}'>{e(d.short)}</a></td>"
            + "".join(f"<td>{e(str(s[k]))}</td>" for k in SUMMARY_HEAD[1:])
            + "</tr>"
        )
    parts.append("</table></div><p>Verdicts:</p><ul>")
    parts += [f"<li><b>{e(name)}</b>: {e(meaning)}</li>" for name, meaning in LEGEND]
    parts.append("</ul>" + "".join(f"<p>{e(p)}</p>" for p in READING) + "</section>")
    parts.append("<nav class='toc' id='contents'><h2>Contents</h2><ul>")
    for d in docs:
        sub = [f"<li><a href='#{d.anchor}-claims'>claims</a></li>"]
        sub += [f"<li><a href='#{a}'>{e(figure_title(c))}</a></li>" for a, _, c, _ in d.figures]
        sub += [f"<li><a href='#{a}'>video: {e(maths(v.caption))}</a></li>" for a, v in d.videos]
        parts.append(f"<li><a href='#{d.anchor}'>{e(d.number)}: {e(d.title)}</a><ul>{''.join(sub)}</ul></li>")
    parts.append("<li><a href='#logs'>logs</a></li></ul></nav>")
    for d in docs:
        parts.append(
            f"<section class='document' id='{d.anchor}'><h2>{e(d.number)}: {e(d.title)}</h2>"
            f"<p>Source: <code>{e(d.source)}</code></p><h3 id='{d.anchor}-claims'>Claims</h3>"
            "<div class='scroll'><table class='claims'><tr><th>claim</th><th>printed</th><th>equations</th>"
            "<th>MuJoCo</th><th>verdict</th><th>behind it</th></tr>"
        )
        for r in d.rows:
            links = ", ".join(f"<a href='{e(href)}'>{e(text)}</a>" for text, href in r.links) or "—"
            parts.append(
                f"<tr class='{r.kind}' id='claim-{e(r.id)}'><td><div class='label'>{e(r.label)}</div>"
                f"<div class='quantity'>{e(r.quantity)}</div>"
                f"<div class='quote'>&ldquo;{e(r.quote)}&rdquo; ({e(r.where)})</div>"
                f"<div class='id'>{e(r.id)}</div></td>"
                f"<td class='num' data-h='printed'>{_numbers(r.printed)}</td>"
                f"<td class='num' data-h='equations'>{_numbers(r.analytic)}</td>"
                f"<td class='num' data-h='MuJoCo'>{_numbers(r.mujoco)}"
                + (f"<div class='includes'>with {e(r.includes)}</div>" if r.includes else "")
                + f"</td><td class='verdict' data-h='verdict'>{e(r.verdict)}</td>"
                f"<td data-h='behind it'>{links}</td></tr>"
            )
        parts.append("</table></div>")
        parts += _html_list("Misprints", d.misprints)
        if d.approximations:
            parts.append("<h3>Approximations</h3>")
        for method, lines in d.approximations:
            parts.append(f"<p>The document's own method: {e(method)}.</p>")
            parts += _html_list(None, lines)
        parts += _html_list("Notes", d.notes) + _html_list("Statements not checked", d.unchecked)
        parts.append("<h3>Figures</h3>")
        for anchor, _, caption, drawing in d.figures:
            data = base64.b64encode(drawing).decode()
            parts.append(
                f"<figure id='{anchor}'><img alt='{e(figure_title(caption))}' src='data:image/svg+xml;base64,{data}'>"
                f"<figcaption>{e(caption)}</figcaption></figure>"
            )
        for anchor, v in d.videos:
            mp4 = folder / v.path
            poster = base64.b64encode(poster_png(mp4, v.poster_s)).decode()
            seconds = mp4_duration_s(mp4)
            parts.append(
                f"<figure id='{anchor}'><video controls preload='metadata' width='640' height='480' "
                f"poster='data:image/png;base64,{poster}' src='{e(v.path)}'></video>"
                f"<figcaption>{e(maths(v.caption))} ({seconds:.1f} s; <a href='{e(v.path)}'>{e(v.path)}</a>)"
                "</figcaption></figure>"
            )
        parts.append("</section>")
    parts.append("<section id='logs'><h2>Logs</h2>" + "".join(f"<p>{e(line)}</p>" for line in LOGS_HOWTO))
    parts.append(
        "<div class='scroll'><table><tr><th>field</th><th>unit</th><th>topic</th><th>meaning</th></tr>"
        + "".join(
            f"<tr><td><code>{e(c.name)}</code></td><td>{e(c.unit)}</td><td>{e(c.topic)}</td><td>{e(c.meaning)}</td></tr>"
            for c in record.TABLE
        )
        + "</table></div>"
    )
    parts.append("<ul>" + "".join(f"<li><a href='{e(p)}'>{e(p)}</a></li>" for p in logs) + "</ul></section>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _numbers(text: str) -> str:
    """Return a value cell's text as HTML: each number (with its sign, error and unit) kept on one line."""
    return ", ".join(f"<span class='n'>{html.escape(part)}</span>" for part in text.split(", "))


def _html_list(title: str | None, lines: tuple[str, ...]) -> list[str]:
    if not lines:
        return []
    e = html.escape
    return [(f"<h3>{e(title)}</h3>" if title else "") + "<ul>" + "".join(f"<li>{e(x)}</li>" for x in lines) + "</ul>"]
