"""A minimal document model rendered to both Markdown and self-contained HTML (no extra dependency).

The report is a list of blocks - headings, paragraphs, tables, images, lists - so the Markdown and
the HTML versions say the same thing and the output is deterministic.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from typing import Sequence

from .compare import format_value


@dataclass
class Document:
    """An ordered list of blocks; `markdown()` and `html()` render it."""

    title: str
    blocks: list[tuple] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", level, text))

    def para(self, text: str) -> None:
        self.blocks.append(("p", text))

    def bullets(self, items: Sequence[str]) -> None:
        self.blocks.append(("ul", list(items)))

    def table(self, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
        cells = [[c if isinstance(c, str) else format_value(c) for c in r] for r in rows]
        self.blocks.append(("table", list(header), cells))

    def image(self, src: str, alt: str) -> None:
        self.blocks.append(("img", src, alt))

    def code(self, text: str) -> None:
        self.blocks.append(("code", text))

    # ------------------------------------------------------------------ renderers
    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out += ["#" * b[1] + " " + b[2], ""]
            elif kind == "p":
                out += [b[1], ""]
            elif kind == "ul":
                out += [f"- {item}" for item in b[1]] + [""]
            elif kind == "table":
                esc = [[c.replace("|", "\\|") for c in row] for row in b[2]]
                out.append("| " + " | ".join(h.replace("|", "\\|") for h in b[1]) + " |")
                out.append("|" + "|".join("---" for _ in b[1]) + "|")
                out += ["| " + " | ".join(row) + " |" for row in esc] + [""]
            elif kind == "img":
                out += [f"![{b[2]}]({b[1]})", ""]
            elif kind == "code":
                out += ["```", b[1], "```", ""]
        return "\n".join(out).rstrip() + "\n"

    def html(self) -> str:
        e = html.escape
        out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
               f"<title>{e(self.title)}</title>",
               "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}"
               "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}"
               "th,td{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}"
               "th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}"
               "pre{background:#f6f6f6;padding:0.6em;overflow-x:auto}</style>",
               "</head>", "<body>", f"<h1>{e(self.title)}</h1>"]
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out.append(f"<h{b[1]}>{e(b[2])}</h{b[1]}>")
            elif kind == "p":
                out.append(f"<p>{e(b[1])}</p>")
            elif kind == "ul":
                out.append("<ul>" + "".join(f"<li>{e(i)}</li>" for i in b[1]) + "</ul>")
            elif kind == "table":
                out.append("<table><thead><tr>" + "".join(f"<th>{e(h)}</th>" for h in b[1]) + "</tr></thead><tbody>")
                out += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in b[2]]
                out.append("</tbody></table>")
            elif kind == "img":
                out.append(f'<figure><img src="{e(b[1])}" alt="{e(b[2])}"><figcaption>{e(b[2])}</figcaption></figure>')
            elif kind == "code":
                out.append(f"<pre>{e(b[1])}</pre>")
        out += ["</body>", "</html>"]
        return "\n".join(out) + "\n"


__all__ = ["Document"]
