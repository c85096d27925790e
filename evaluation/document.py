"""A minimal document model rendered to both Markdown and self-contained HTML (no extra dependency).

The report is a list of blocks - headings, paragraphs, tables, images, lists - so the Markdown and
the HTML versions say the same thing and the output is deterministic.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path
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

    def links(self, items: Sequence[tuple[str, str]]) -> None:
        """A list of (href, text) links, e.g. to the files written beside the document."""
        self.blocks.append(("links", list(items)))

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
            elif kind == "links":
                out += [f"- [{text}]({href})" for href, text in b[1]] + [""]
        return "\n".join(out).rstrip() + "\n"

    def html(self, embed_from: str | Path | None = None) -> str:
        """The document as HTML that reads at a phone's width and a desktop's (viewport meta,
        tables scroll inside their box). With `embed_from` (the folder holding the images) every
        image is embedded as a data URI, so the one file is self-contained."""
        def e(text: str) -> str:  # escaped, with `code` spans as <code> rather than backticks shown
            return re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(text))

        def src(name: str) -> str:
            if embed_from is None:
                return html.escape(name)
            data = base64.b64encode((Path(embed_from) / name).read_bytes()).decode("ascii")
            return f"data:image/png;base64,{data}"

        out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
               '<meta name="viewport" content="width=device-width, initial-scale=1">',
               f"<title>{html.escape(self.title.replace('`', ''))}</title>",
               "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}"
               ".table{overflow-x:auto;max-width:100%}"
               "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}"
               "th,td{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}"
               "th{background:#eee}img{max-width:100%;height:auto;border:1px solid #ddd;margin:0.5em 0}"
               "figure{margin:1em 0}code{background:#f3f3f3;padding:0 2px}"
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
                out.append('<div class="table"><table><thead><tr>' + "".join(f"<th>{e(h)}</th>" for h in b[1])
                           + "</tr></thead><tbody>")
                out += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in b[2]]
                out.append("</tbody></table></div>")
            elif kind == "img":
                out.append(f'<figure><img src="{src(b[1])}" alt="{html.escape(b[2])}"><figcaption>{e(b[2])}'
                           "</figcaption></figure>")
            elif kind == "code":
                out.append(f"<pre>{html.escape(b[1])}</pre>")
            elif kind == "links":
                out.append("<ul>" + "".join(f'<li><a href="{html.escape(href)}">{e(text)}</a></li>'
                                            for href, text in b[1]) + "</ul>")
        out += ["</body>", "</html>"]
        return "\n".join(out) + "\n"


__all__ = ["Document"]
