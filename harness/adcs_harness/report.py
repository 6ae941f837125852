"""HTML reports: sections of key/value tables, free text and PNG figures saved next to the HTML."""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence


def fmt(value: Any) -> str:
    """Human format of a number or value: 4 significant digits, inf shown as 'not settled'."""
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "not settled" if value > 0 else "-inf"
        if math.isnan(value):
            return "NaN"
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt(v) for v in value) + "]"
    return str(value)


@dataclass
class Section:
    title: str
    text: str = ""
    rows: list[tuple[str, Any]] = field(default_factory=list)
    table: tuple[Sequence[str], Sequence[Sequence[Any]]] | None = None  # (header, rows)
    figures: list[str] = field(default_factory=list)  # PNG file names relative to the report


def write_html(path: Path, title: str, sections: Sequence[Section]) -> Path:
    """Write a self-contained HTML page (figures referenced as sibling PNG files)."""
    out = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
        "text-align:right}th{background:#eee}td:first-child{text-align:left}img{max-width:100%}"
        ".pass{color:#070;font-weight:bold}.fail{color:#b00;font-weight:bold}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    for s in sections:
        out.append(f"<h2>{html.escape(s.title)}</h2>")
        if s.text:
            out.append(f"<p>{html.escape(s.text)}</p>")
        if s.rows:
            out.append("<table>")
            for k, v in s.rows:
                cls = ""
                if isinstance(v, bool):
                    cls = " class='pass'" if v else " class='fail'"
                out.append(f"<tr><td>{html.escape(k)}</td><td{cls}>{html.escape(fmt(v))}</td></tr>")
            out.append("</table>")
        if s.table:
            header, rows = s.table
            out.append("<table><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in header) + "</tr>")
            for r in rows:
                out.append("<tr>" + "".join(f"<td>{html.escape(fmt(c))}</td>" for c in r) + "</tr>")
            out.append("</table>")
        for fig in s.figures:
            out.append(f"<p><img src='{html.escape(fig)}' alt='{html.escape(fig)}'></p>")
    out.append("</body></html>")
    path.write_text("\n".join(out))
    return path
