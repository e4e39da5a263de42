"""Plain tables as aligned text, Markdown or CSV."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

Cell = object


def _text(value: Cell, digits: int) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.3e}"
    return str(value)


def format_table(
    headers: Sequence[str], rows: Sequence[Sequence[Cell]], style: str = "text", digits: int = 6
) -> str:
    """style: "text" (aligned columns), "md" (Markdown) or "csv" (full precision)."""
    if style == "csv":
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(headers)
        writer.writerows(
            [["" if v is None else repr(v) if isinstance(v, float) else v for v in row] for row in rows]
        )
        return buffer.getvalue()
    cells = [[_text(value, digits) for value in row] for row in rows]
    if style == "md":
        lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        lines += ["| " + " | ".join(row) + " |" for row in cells]
        return "\n".join(lines) + "\n"
    widths = [
        max(len(str(h)), *(len(row[i]) for row in cells)) if cells else len(str(h))
        for i, h in enumerate(headers)
    ]

    def line(values: Sequence[str]) -> str:
        return "  ".join(
            str(v).rjust(w) if i else str(v).ljust(w) for i, (v, w) in enumerate(zip(values, widths))
        )

    return "\n".join([line(headers), line(["-" * w for w in widths]), *(line(row) for row in cells)]) + "\n"
