"""Tables that fit the terminal: the layout of every table the ``regret-search`` CLI prints.

A :class:`FitTable` is filled like a :class:`rich.table.Table` (``add_column``,
``add_row``) and printed with ``console.print``; at print time it picks the first of these
layouts that fits the console's width, so that no line is longer than the terminal and no
header or number is cut with "…":

1. the table as built, headers and cells on one line;
2. the same with headers broken over lines (after a space, ``-``, ``/`` or ``_``);
3. the same with every interval cell ``"mean [low, high]"`` on two lines (mean, interval);
4. one table per value of the first key column (say the scenario), when there are two or
   more key columns or the first repeats;
5. transposed, one row per value column and one column per row (split into as many tables
   as needed, ``(part i of n)``), for tables of numbers with many columns;
6. the last resort for a very narrow terminal: one small table per row, each field of the
   row with its value, folded to the width.

Columns are *keys* (the row's labels, left-aligned, never wrapped), *values* (numbers,
right-aligned, never wrapped) or *text* (prose, wrapped to at least
:data:`TEXT_MIN_WIDTH` cells). The width is the console's: the ``COLUMNS`` variable, else
the terminal's, else rich's default of 80 columns when the output is not a terminal (a
pipe, a file, CI logs). :func:`make_console` builds that console; ``--json`` prints
machine-readable output instead of tables.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from rich.cells import cell_len
from rich.console import Console, ConsoleOptions, RenderResult
from rich.table import Table
from rich.text import Text

#: Narrowest console the CLI prints to (a narrower ``COLUMNS`` is raised to it).
MIN_WIDTH = 40
#: Narrowest a wrapped text column is made before a layout counts as not fitting (the
#: last resort goes below it).
TEXT_MIN_WIDTH = 30
#: A header is broken over lines no narrower than this (or its column's cells).
HEADER_MIN_WIDTH = 8
#: Where a header may be broken: after one of these characters.
_HEADER_BREAK = re.compile(r"[^ \-/_]+[ \-/_]*|[ \-/_]+")
#: Where an interval cell is split onto two lines: before its bracket.
_SPLIT = re.compile(r" (?=[\[(])")


def make_console(*, stderr: bool = False) -> Console:
    """The console of the CLI: the terminal's width (``COLUMNS``, else 80 when not a tty).

    A width below :data:`MIN_WIDTH` (``COLUMNS=0``, a tiny window) is raised to it.

    Args:
        stderr: Write to standard error instead (used with ``--json``, so that standard
            output holds only the JSON object while progress bars and notices still show).
    """
    console = Console(stderr=stderr)
    if console.width < MIN_WIDTH:
        console = Console(stderr=stderr, width=MIN_WIDTH)
    return console


def fmt_interval(mean: float, low: float, high: float) -> str:
    """``"mean [low, high]"`` with as many decimals as the magnitude allows (compact).

    Decimals by the mean's magnitude (so the cells of one metric line up): two below 100,
    one below 1000, none above; four or five significant digits, enough for a table
    (``summary.json`` keeps the full values).
    """
    size = abs(mean) if math.isfinite(mean) else 0.0
    d = 2 if size < 100 else 1 if size < 1000 else 0
    return f"{mean:.{d}f} [{low:.{d}f}, {high:.{d}f}]"


def wrap_header(header: str, width: int) -> str:
    """``header`` broken into lines of at most ``width`` cells, at its natural breaks.

    A break comes after a space, ``-``, ``/`` or ``_``; a word longer than ``width`` stays
    whole (its column is then as wide as the word).
    """
    lines: list[str] = []
    line = ""
    for token in _HEADER_BREAK.findall(header):
        if line and cell_len((line + token).rstrip()) > width:
            lines.append(line.rstrip())
            line = token.lstrip()
        else:
            line += token
    if line.strip():
        lines.append(line.rstrip())
    return "\n".join(lines) or header


def _width(text: str) -> int:
    return max((cell_len(line) for line in text.split("\n")), default=0)


def _longest_word(text: str) -> int:
    return max((cell_len(w) for w in text.split()), default=0)


def _text(text: str | None) -> Text | None:
    """Titles and captions as plain text (a ``[`` in them is not rich markup)."""
    return None if text is None else Text(text)


def _split(cell: str) -> str:
    return _SPLIT.sub("\n", cell, count=1)


@dataclass
class _Col:
    header: str
    kind: str  # "key", "value" or "text"
    justify: str


class FitTable:
    """A table that lays itself out to fit the console (see the module docstring).

    Args:
        title: Shown above the table (wrapped to its width).
        caption: Shown below the table (a legend, for example).
        keys: How many leading columns label the row (default 1); later columns hold values.
        transposed_label: Header of the label column when the table is transposed (what
            the original column headers are, e.g. ``"metric"``).
    """

    def __init__(
        self,
        title: str | None = None,
        *,
        caption: str | None = None,
        keys: int = 1,
        transposed_label: str = "",
    ) -> None:
        """An empty table; add columns, then rows."""
        self.title = title
        self.caption = caption
        self.keys = keys
        self.transposed_label = transposed_label
        self.columns: list[_Col] = []
        self.rows: list[list[str]] = []

    def add_column(self, header: str, *, justify: str | None = None, wrap: bool = False) -> None:
        """Add a column: a key (the first ``keys``), a value, or wrapped text (``wrap``).

        Args:
            header: The column's heading.
            justify: ``"left"``, ``"right"`` or ``"center"`` (default: left for keys and
                text, right for values).
            wrap: Whether the column holds prose that may be wrapped over lines.
        """
        kind = "key" if len(self.columns) < self.keys else "text" if wrap else "value"
        default = "right" if kind == "value" else "left"
        self.columns.append(_Col(header, kind, justify or default))

    def add_row(self, *cells: Any) -> None:
        """Add a row: one cell (converted with ``str``) per column."""
        if len(cells) != len(self.columns):
            raise ValueError(
                f"cells = {len(cells)} is out of range: expected {len(self.columns)} "
                "(one per column)"
            )
        self.rows.append([str(c) for c in cells])

    # -- layout ---------------------------------------------------------------------
    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        """Yield the first layout that fits ``options.max_width`` (see the module)."""
        yield from self._layouts(options.max_width)

    def _layouts(self, width: int) -> list[Table]:
        for wrapped, split in ((False, False), (True, False), (True, True)):
            table = self._table(self.columns, self.rows, width, wrapped, split, self.title)
            if table is not None:
                return [table]
        grouped = self._grouped(width)
        if grouped is not None:
            return grouped
        transposed = self._transposed(width)
        if transposed is not None:
            return transposed
        return self._records()

    def _records(self) -> list[Table]:
        """Layout 6: one two-column table per row (its fields and values), folded."""
        tables = []
        for n, row in enumerate(self.rows):
            label = " / ".join(row[: self.keys]) or f"row {n + 1}"
            title = f"{self.title}: {label}" if self.title and n == 0 else label
            table = Table(title=_text(title), title_justify="left", show_header=False)
            table.add_column(overflow="fold")
            table.add_column(overflow="fold")
            for col, cell in zip(self.columns[self.keys :], row[self.keys :], strict=True):
                table.add_row(Text(col.header), Text(cell))
            tables.append(table)
        if tables and self.caption:
            tables[-1].caption = _text(self.caption)
        return tables

    def _grouped(self, width: int) -> list[Table] | None:
        """Layout 4: one table per value of the first key column, if every one fits."""
        groups = list(dict.fromkeys(r[0] for r in self.rows))
        if len(self.columns) < 2 or not (
            (self.keys >= 2 and len(groups) > 1)
            or (self.keys == 1 and 1 < len(groups) < len(self.rows))
        ):
            return None
        tables: list[Table] = []
        for g in groups:
            part = FitTable(
                f"{self.title}: {g}" if self.title else g,
                keys=self.keys - 1,
                transposed_label=self.transposed_label,
            )
            part.columns = self.columns[1:]
            part.rows = [r[1:] for r in self.rows if r[0] == g]
            fitted = part._fitting(width)
            if fitted is None:
                return None
            tables += fitted
        if self.caption:
            tables[-1].caption = _text(self.caption)
        return tables

    def _fitting(self, width: int) -> list[Table] | None:
        """Layouts 1 to 3, else ``None``: a group of layout 4."""
        for wrapped, split in ((False, False), (True, False), (True, True)):
            table = self._table(self.columns, self.rows, width, wrapped, split, self.title)
            if table is not None:
                return [table]
        return None

    def _table(
        self,
        columns: Sequence[_Col],
        rows: Sequence[Sequence[str]],
        width: int,
        wrapped: bool,
        split: bool,
        title: str | None,
    ) -> Table | None:
        """The table in one layout, or ``None`` when it is wider than ``width``."""
        if split:
            rows = [
                [_split(c) if col.kind == "value" else c for c, col in zip(r, columns, strict=True)]
                for r in rows
            ]
        widths, headers = [], []
        for i, col in enumerate(columns):
            cells = [r[i] for r in rows]
            if col.kind == "text":
                full = max([_width(col.header), *map(_width, cells)])
                floor = max([TEXT_MIN_WIDTH, *map(_longest_word, [col.header, *cells])])
                w = min(full, floor)
                headers.append(col.header)
            else:
                w = max(map(_width, cells), default=0)
                header = (
                    wrap_header(col.header, max(w, HEADER_MIN_WIDTH)) if wrapped else col.header
                )
                w = max(w, _width(header))
                headers.append(header)
            widths.append(w)
        if sum(widths) + 3 * len(columns) + 1 > width:
            return None
        table = Table(title=_text(title), caption=_text(self.caption), title_justify="left")
        for col, header, w in zip(columns, headers, widths, strict=True):
            if col.kind == "text":
                table.add_column(Text(header), justify=col.justify, overflow="fold", min_width=w)  # type: ignore[arg-type]
            else:
                table.add_column(Text(header), justify=col.justify, no_wrap=True, min_width=w)  # type: ignore[arg-type]
        for r in rows:
            table.add_row(*(Text(c) for c in r))
        return table

    def _transposed(self, width: int) -> list[Table] | None:
        """Layout 5: one row per value column, one column per row, in parts that fit.

        Cells stay on one line unless two-line cells need fewer parts.
        """
        if any(c.kind == "text" for c in self.columns) or not self.rows:
            return None
        k = self.keys
        keys = "\n".join(c.header for c in self.columns[:k])
        label = _Col(self.transposed_label or keys, "key", "left")
        values = self.columns[k:]
        heads = ["\n".join(r[:k]) for r in self.rows]
        label_w = max([_width(label.header), *(_width(c.header) for c in values)])
        best: tuple[list[list[int]], list[list[str]]] | None = None
        for split in (False, True):
            cells = [
                [_split(r[k + j]) if split else r[k + j] for r in self.rows]
                for j in range(len(values))
            ]
            widths = [
                self._head_width(heads[i], [row[i] for row in cells]) for i in range(len(heads))
            ]
            parts: list[list[int]] = [[]]
            used = label_w + 3
            for i, w in enumerate(widths):
                if used + w + 3 + 1 > width:
                    if not parts[-1]:
                        break  # a single column does not fit
                    parts.append([])
                    used = label_w + 3
                parts[-1].append(i)
                used += w + 3
            else:
                if best is None or len(parts) < len(best[0]):
                    best = (parts, cells)
        if best is None:
            return None
        parts, cells = best
        return [
            self._part(p, n, len(parts), heads, cells, values, label) for n, p in enumerate(parts)
        ]

    @staticmethod
    def _head_width(head: str, cells: Sequence[str]) -> int:
        w = max(map(_width, cells), default=0)
        return max(w, *(_width(wrap_header(line, max(w, 1))) for line in head.split("\n")))

    def _part(
        self,
        part: list[int],
        n: int,
        total: int,
        heads: list[str],
        cells: list[list[str]],
        values: list[_Col],
        label: _Col,
    ) -> Table:
        title = self.title or ""
        if total > 1:
            title = f"{title} (part {n + 1} of {total})".strip()
        table = Table(title=_text(title or None), title_justify="left")
        table.add_column(Text(label.header), no_wrap=True)
        for i in part:
            w = max(_width(row[i]) for row in cells)
            head = "\n".join(wrap_header(line, max(w, 1)) for line in heads[i].split("\n"))
            table.add_column(
                Text(head), justify="right", no_wrap=True, min_width=max(w, _width(head))
            )
        for j, col in enumerate(values):
            table.add_row(Text(col.header), *(Text(cells[j][i]) for i in part))
        if n == total - 1 and self.caption:
            table.caption = _text(self.caption)
        return table


def widest_line(lines: Iterable[str]) -> int:
    """The widest of ``lines`` in terminal cells (what a width test checks)."""
    return max((cell_len(line) for line in lines), default=0)
