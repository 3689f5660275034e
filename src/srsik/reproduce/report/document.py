"""A small document model rendered both as Markdown and as self-contained HTML.

The report is built once as a list of blocks (headings, paragraphs, bullet lists, tables,
images) and rendered twice, so ``report.md`` and ``report.html`` can never disagree. Inline
``code``, **bold**, *emphasis* and [links](target) are the only markup (:func:`inline_html`; a
link to a ``.md`` page of the report points at its ``.html`` twin in the HTML); a lone
asterisk between spaces (``scale * command``) is a product, not markup.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_BOLD = re.compile(r"\*\*(?=\S)(.+?)(?<=\S)\*\*")
_EMPHASIS = re.compile(r"(?<![\w*])\*(?=[^\s*])(.+?)(?<=[^\s*])\*(?![\w*])")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")


def _html_target(target: str) -> str:
    """A link's target in the HTML: a page of the report written as .md is read as .html."""
    return target[: -len(".md")] + ".html" if target.endswith(".md") else target


def inline_html(text: str) -> str:
    """The report's inline Markdown as HTML: code spans verbatim, then links, bold, emphasis."""
    out = []
    for k, part in enumerate(re.split(r"`([^`]+)`", text)):
        if k % 2:  # inside a code span: no other markup applies
            out.append(f"<code>{html.escape(part)}</code>")
            continue
        escaped = html.escape(part, quote=False)
        escaped = _LINK.sub(
            lambda m: f'<a href="{html.escape(_html_target(m[2]))}">{m[1]}</a>', escaped
        )
        escaped = _BOLD.sub(r"<b>\1</b>", escaped)
        out.append(_EMPHASIS.sub(r"<em>\1</em>", escaped))
    return "".join(out)


@dataclass
class Document:
    """Blocks of the report, rendered both as Markdown and as HTML."""

    blocks: list[tuple[str, Any]] = field(default_factory=list)

    def heading(self, level: int, text: str) -> None:
        self.blocks.append(("heading", (level, text)))

    def paragraph(self, text: str) -> None:
        self.blocks.append(("paragraph", text))

    def bullets(self, items: list[str]) -> None:
        self.blocks.append(("bullets", items))

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        self.blocks.append(("table", (header, rows)))

    def image(self, path: Path, caption: str) -> None:
        self.blocks.append(("image", (path, caption)))

    def markdown(self, root: Path) -> str:
        """Markdown, with image paths relative to ``root`` (the report's folder)."""
        out: list[str] = []
        for kind, value in self.blocks:
            if kind == "heading":
                out.append("#" * value[0] + " " + value[1])
            elif kind == "paragraph":
                out.append(value)
            elif kind == "bullets":
                out.append("\n".join(f"- {item}" for item in value))
            elif kind == "table":
                header, rows = value
                cells = [cell.replace("|", "\\|") for cell in header]
                lines = ["| " + " | ".join(cells) + " |", "|" + "---|" * len(header)]
                lines += [
                    "| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |"
                    for row in rows
                ]
                out.append("\n".join(lines))
            elif kind == "image":
                path, caption = value
                out.append(f"![{caption}]({path.relative_to(root).as_posix()})\n\n*{caption}*")
        return "\n\n".join(out) + "\n"

    def html(self, title: str) -> str:
        """One HTML page with the images embedded as base64 data."""

        out = [
            "<!DOCTYPE html><html><head><meta charset='utf-8'>",
            f"<title>{html.escape(title)}</title>",
            "<style>body{font-family:sans-serif;max-width:1150px;margin:2em auto;line-height:1.45}"
            "table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #bbb;"
            "padding:3px 7px;text-align:left}th{background:#eee}img{max-width:100%}"
            "figcaption{font-style:italic;margin-bottom:1.5em}code{background:#f3f3f3}</style>",
            "</head><body>",
        ]
        for kind, value in self.blocks:
            if kind == "heading":
                out.append(f"<h{value[0]}>{inline_html(value[1])}</h{value[0]}>")
            elif kind == "paragraph":
                out.append(f"<p>{inline_html(value)}</p>")
            elif kind == "bullets":
                out.append("<ul>" + "".join(f"<li>{inline_html(i)}</li>" for i in value) + "</ul>")
            elif kind == "table":
                header, rows = value
                out.append(
                    "<table><tr>"
                    + "".join(f"<th>{inline_html(h)}</th>" for h in header)
                    + "</tr>"
                    + "".join(
                        "<tr>" + "".join(f"<td>{inline_html(c)}</td>" for c in row) + "</tr>"
                        for row in rows
                    )
                    + "</table>"
                )
            elif kind == "image":
                path, caption = value
                mime = "image/gif" if path.suffix == ".gif" else "image/png"
                data = base64.b64encode(path.read_bytes()).decode("ascii")
                out.append(
                    f"<figure><img src='data:{mime};base64,{data}' alt='{html.escape(caption)}'>"
                    f"<figcaption>{inline_html(caption)}</figcaption></figure>"
                )
        out.append("</body></html>")
        return "\n".join(out)
