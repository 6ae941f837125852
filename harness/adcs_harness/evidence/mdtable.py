"""The Markdown tables the evidence checkers read from the docs (deviations, justifications, non-compliances)."""

from __future__ import annotations


def table_after(text: str, marker: str) -> list[list[str]] | None:
    """The cells of each row (header and separator included) of the first pipe table that follows marker in
    text, up to the first line after it that is not a table row; None when marker is absent."""
    if marker not in text:
        return None
    rows: list[list[str]] = []
    for line in text.split(marker, 1)[1].splitlines():
        s = line.strip()
        if not s.startswith("|"):
            if rows:
                break
            continue
        rows.append([c.strip() for c in s.strip("|").split("|")])
    return rows
