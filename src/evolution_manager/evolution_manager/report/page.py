"""The report's pages: `index.html` (self-contained: inline CSS, images beside it, no script, no network)
and `summary.md`, both written from one list of blocks so that they always hold the same content.

Blocks: `H2(text)`, `Para(text)`, `Banner(text)` (highlighted, under the title), `Pre(text, summary)`
(collapsed in HTML when `summary` is set),
`Figure(path, caption)` (path relative to the report directory) and `TableBlock(table, csv_name)`.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from evolution_manager.report.files import naming
from evolution_manager.report.tables import Table, cell, markdown_table


@dataclass(frozen=True)
class H2:
    """A section heading."""

    text: str


@dataclass(frozen=True)
class Para:
    """A paragraph of text."""

    text: str


@dataclass(frozen=True)
class Banner:
    """A highlighted paragraph under the title (the report's size beside the paper's)."""

    text: str


@dataclass(frozen=True)
class Pre:
    """Preformatted text (commands, config files)."""

    text: str
    summary: str = ""


@dataclass(frozen=True)
class Figure:
    """An image beside the page, with its caption."""

    path: str
    caption: str


@dataclass(frozen=True)
class TableBlock:
    """A table (its CSV is linked under it)."""

    table: Table


Block = H2 | Para | Banner | Pre | Figure | TableBlock

STYLE = """
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; } th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption, .note { color: #555; font-size: 0.9em; }
p.banner { background: #fff4d6; border: 1px solid #e0c060; padding: 0.6em; font-weight: bold; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }
"""


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _html_table(table: Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = []
    for row in table.rows:
        cells = []
        for value in row:
            text = html.escape(cell(value))
            cls = (
                ' class="num"'
                if _is_number(value) and not (isinstance(value, float) and math.isnan(value))
                else ""
            )
            cells.append(f"<td{cls}>{text}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def write_html(path: Path, title: str, blocks: list[Block]) -> Path:
    """Write index.html (inline CSS, relative image links; no script, no network)."""
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    for block in blocks:
        if isinstance(block, H2):
            parts.append(f"<h2>{html.escape(block.text)}</h2>")
        elif isinstance(block, Para):
            parts.append(f"<p>{html.escape(block.text)}</p>")
        elif isinstance(block, Banner):
            parts.append(f'<p class="banner">{html.escape(block.text)}</p>')
        elif isinstance(block, Pre):
            pre = f"<pre>{html.escape(block.text)}</pre>"
            parts.append(
                f"<details><summary>{html.escape(block.summary)}</summary>{pre}</details>"
                if block.summary
                else pre
            )
        elif isinstance(block, Figure):
            src = html.escape(block.path)
            parts.append(
                f'<figure><a href="{src}"><img src="{src}" alt="{html.escape(block.caption)}"></a>'
                f"<figcaption>{html.escape(block.caption)}</figcaption></figure>"
            )
        else:
            table = block.table
            parts.append(f"<h3>{html.escape(table.title)}</h3>{_html_table(table)}")
            note = f"{html.escape(table.note)} " if table.note else ""
            parts.append(f'<p class="note">{note}Data: <a href="{table.name}.csv">{table.name}.csv</a></p>')
    parts.append("</body></html>")
    with naming(path):
        path.write_text("\n".join(parts) + "\n", encoding="utf-8")
    return path


def write_markdown(path: Path, title: str, blocks: list[Block]) -> Path:
    """Write summary.md with the same blocks as index.html."""
    parts = [f"# {title}\n"]
    for block in blocks:
        if isinstance(block, H2):
            parts.append(f"## {block.text}\n")
        elif isinstance(block, Para):
            parts.append(f"{block.text}\n")
        elif isinstance(block, Banner):
            parts.append(f"> **{block.text}**\n")
        elif isinstance(block, Pre):
            code = f"```\n{block.text.rstrip()}\n```\n"
            # GitHub-flavoured Markdown shows <details> collapsed, as index.html does
            summary = f"<details><summary>{html.escape(block.summary)}</summary>\n\n{code}\n</details>\n"
            parts.append(summary if block.summary else code)
        elif isinstance(block, Figure):
            parts.append(f"![{Path(block.path).stem}]({block.path})\n\n{block.caption}\n")
        else:
            table = block.table
            parts.append(f"### {table.title}\n\n{markdown_table(table.header, table.rows)}")
            parts.append(
                (f"{table.note} " if table.note else "") + f"Data: [{table.name}.csv]({table.name}.csv)\n"
            )
    with naming(path):
        path.write_text("\n".join(parts), encoding="utf-8")
    return path
