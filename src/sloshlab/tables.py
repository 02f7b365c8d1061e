"""Numeric CSV tables: one reader and one writer, with row-numbered errors.

Every CSV the package reads (end-effector and joint trajectories, measured and predicted
height series, pixel tracks, the validation's motion spans) goes through
:func:`read_table`, and every numeric CSV it writes through :func:`write_table`. The
reader splits the lines, finds the separator, the header and the data rows, and keeps
the file's own line number (1-based, as an editor shows it) of every row, so that every
message names the file and the line: ``traj.csv: row 12, column 4: 'abc' is not a
number``. It does not interpret columns; each format's reader does that.

Layout rules: fields separated by ``;`` or ``,`` (given, or the first non-blank line
decides: ``;`` when it holds one); no quoting; blank lines skipped anywhere; an
optional comment prefix (lines starting with it are skipped); a header when the first
non-blank line is not all numbers (``header="auto"``), or always/never.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sloshlab.errors import DataFileError

__all__ = ["Table", "read_table", "write_table"]


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class Table:
    """The rows of a CSV file as text, with their line numbers.

    Attributes
    ----------
    path : Path
        The file read (named in every message).
    sep : str
        The field separator, ``;`` or ``,``.
    header : tuple of str or None
        The header's names (stripped, case kept), or None when the file has none.
    first_line : int
        Line number (1-based) of the first non-blank line: the header when there is
        one, else the first data row.
    rows : tuple of tuple of str
        The data rows' fields, unstripped.
    lines : ndarray of int64, shape (n_rows,)
        Line number (1-based) of each data row in the file.
    """

    path: Path
    sep: str
    header: tuple[str, ...] | None
    first_line: int
    rows: tuple[tuple[str, ...], ...]
    lines: NDArray[np.int64]

    @property
    def n_columns(self) -> int:
        """Number of fields of the header, else of the first data row."""
        if self.header is not None:
            return len(self.header)
        return len(self.rows[0]) if self.rows else 0

    def _label(self, col: int) -> str:
        if self.header is not None and col < len(self.header):
            return self.header[col]
        return str(col + 1)

    def column(
        self, col: int, *, what: str = "", missing: bool = False
    ) -> NDArray[np.float64]:
        """Parse column ``col`` (0-based) as floats, naming the row of a bad cell.

        Parameters
        ----------
        col : int
            Column index (0-based; messages name it 1-based or by its header name).
        what : str
            What the column holds ("time", "height"), said in the message.
        missing : bool
            When True an empty cell or ``nan`` is a missing value (NaN); otherwise it
            is an error like any non-number. Infinite values are returned as they are.

        Returns
        -------
        ndarray, shape (n_rows,)

        Raises
        ------
        DataFileError
            A cell that is not a number (or a row too short to hold the column).
        """
        out = np.empty(len(self.rows))
        for k, row in enumerate(self.rows):
            cell = row[col].strip() if col < len(row) else ""
            if missing and (cell == "" or cell.lower() == "nan"):
                out[k] = math.nan
                continue
            try:
                out[k] = float(cell)
            except ValueError:
                msg = (
                    f"{self.path}: row {int(self.lines[k])}, column {self._label(col)}: "
                    f"{what + ' ' if what else ''}{cell!r} is not a number"
                )
                raise DataFileError(msg) from None
        return out

    def numbers(self, columns: Sequence[int] | None = None) -> NDArray[np.float64]:
        """Parse the table (or ``columns`` of it) as finite floats.

        Returns
        -------
        ndarray, shape (n_rows, n_columns)

        Raises
        ------
        DataFileError
            A cell that is not a number, or NaN or infinite, naming row and column.
        """
        cols = range(self.n_columns) if columns is None else columns
        values = np.empty((len(self.rows), len(cols)))
        for r, (line, row) in enumerate(zip(self.lines, self.rows, strict=True)):
            for j, col in enumerate(cols):
                field = row[col] if col < len(row) else ""
                try:
                    values[r, j] = float(field)
                except ValueError:
                    msg = (
                        f"{self.path}: row {int(line)}, column {self._label(col)}: "
                        f"{field.strip()!r} is not a number"
                    )
                    raise DataFileError(msg) from None
        bad = ~np.isfinite(values)
        if bad.any():
            r, j = np.argwhere(bad)[0]
            msg = (
                f"{self.path}: row {int(self.lines[r])}, column "
                f"{self._label(cols[j])} is {values[r, j]} (NaN or infinite)"
            )
            raise DataFileError(msg)
        return values

    def index(
        self, names: Sequence[str], *, aliases: Mapping[str, str] | None = None
    ) -> list[int]:
        """Return the column index of each of ``names`` (header matched without case).

        Raises
        ------
        DataFileError
            The file has no header, or the header lacks one of ``names``.
        """
        if self.header is None:
            msg = (
                f"{self.path}: row {self.first_line}: no header; expected {list(names)}"
            )
            raise DataFileError(msg)
        al = aliases or {}
        canon = [al.get(h.lower(), h.lower()) for h in self.header]
        missing = [n for n in names if n.lower() not in canon]
        if missing:
            msg = (
                f"{self.path}: row {self.first_line}: missing column(s) {missing}; "
                f"header is {list(self.header)}"
            )
            raise DataFileError(msg)
        return [canon.index(n.lower()) for n in names]


def read_table(
    path: str | Path,
    *,
    sep: str | None = None,
    header: Literal["auto", "required", "none"] = "auto",
    comment: str | None = None,
    n_columns: Sequence[int] | None = None,
    skip_empty_rows: bool = False,
    min_rows: int = 1,
) -> Table:
    """Read a CSV file into its rows, keeping every row's line number.

    Parameters
    ----------
    path : str or Path
        The file.
    sep : str, optional
        Field separator; by default ``;`` when the first non-blank line holds one,
        else ``,``.
    header : {"auto", "required", "none"}
        ``auto``: the first non-blank line is a header when one of its fields is not
        a number; ``required``: it always is; ``none``: there is none.
    comment : str, optional
        Lines whose first non-blank characters are this prefix are skipped.
    n_columns : sequence of int, optional
        Admissible numbers of fields per row (all rows alike); default: the header's
        (or the first row's) count.
    skip_empty_rows : bool
        Also skip rows whose fields are all blank (``,,,``).
    min_rows : int
        Fewest data rows accepted.

    Returns
    -------
    Table

    Raises
    ------
    DataFileError
        Unreadable or empty file, fewer than ``min_rows`` data rows, a row with another
        number of fields than the first (or than ``n_columns`` allows), or a header
        with another number of names than the rows have fields. The message names the
        file and the row (its line number).
    """
    p = Path(path)
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as err:
        why = err.strerror if isinstance(err, OSError) else "not a text file"
        msg = f"{p}: cannot read file ({why})"
        raise DataFileError(msg) from err
    numbered = [
        (i, line)
        for i, line in enumerate(text.splitlines(), start=1)
        if line.strip()
        and not (comment is not None and line.lstrip().startswith(comment))
    ]
    if not numbered:
        msg = f"{p}: file is empty"
        raise DataFileError(msg)
    first_no, first_text = numbered[0]
    fs = sep if sep is not None else (";" if ";" in first_text else ",")
    split = [(i, tuple(line.split(fs))) for i, line in numbered]
    if skip_empty_rows:
        split = [(i, f) for i, f in split if any(c.strip() for c in f)]
        if not split:
            msg = f"{p}: file is empty"
            raise DataFileError(msg)
        first_no = split[0][0]
    names: tuple[str, ...] | None = None
    first = split[0][1]
    if header == "required" or (
        header == "auto" and not all(_is_number(v) for v in first)
    ):
        names = tuple(h.strip() for h in first)
        split = split[1:]
    rows: list[tuple[str, ...]] = []
    lines: list[int] = []
    for i, fields in split:
        if n_columns is not None and len(fields) not in n_columns:
            expected = " or ".join(str(n) for n in n_columns)
            msg = (
                f"{p}: row {i} has {len(fields)} columns; expected {expected} "
                f"separated by {fs!r} like row {first_no}"
            )
            raise DataFileError(msg)
        # every row as wide as the first; without n_columns, as wide as the header
        if names is not None and n_columns is None:
            width, ref, what = len(names), first_no, " (the header)"
        elif rows:
            width, ref, what = len(rows[0]), lines[0], ""
        else:
            width = len(fields)
        if len(fields) != width:
            msg = (
                f"{p}: row {i} has {len(fields)} columns but row {ref}{what} has "
                f"{width}; a missing value is an empty field (truncated line or "
                "wrong separator?)"
            )
            raise DataFileError(msg)
        rows.append(fields)
        lines.append(i)
    if len(rows) < min_rows:
        msg = (
            f"{p}: no data rows"
            if not rows
            else f"{p}: too few data rows ({len(rows)}); expected {min_rows} or more"
        )
        raise DataFileError(msg)
    if names is not None and rows and len(names) != len(rows[0]):
        msg = (
            f"{p}: row {first_no} (the header) has {len(names)} names but the rows "
            f"have {len(rows[0])} columns"
        )
        raise DataFileError(msg)
    return Table(
        path=p,
        sep=fs,
        header=names,
        first_line=first_no,
        rows=tuple(rows),
        lines=np.asarray(lines, dtype=np.int64),
    )


def write_table(
    path: str | Path,
    columns: Mapping[str, ArrayLike],
    *,
    sep: str = ",",
    fmt: str = "%.9g",
    header: bool = True,
) -> Path:
    """Write equal-length columns as a CSV with a header line and a fixed float format.

    Parameters
    ----------
    path : str or Path
        The file (its folder is created).
    columns : mapping of str to array_like
        Header name -> values, each shape (n_rows,); written in the mapping's order.
    sep : str
        Field separator.
    fmt : str
        ``%``-format of every value (``%.9g``: float32-exact and round-trips to 1e-9
        relative).
    header : bool
        Write the names as the first line.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    DataFileError
        Columns of unequal length, or the file cannot be written.
    """
    p = Path(path)
    arrays = [np.asarray(v, dtype=np.float64).reshape(-1) for v in columns.values()]
    lengths = {a.shape[0] for a in arrays}
    if len(lengths) > 1:
        sizes = {k: a.shape[0] for k, a in zip(columns, arrays, strict=True)}
        msg = f"{p}: columns of unequal length {sizes}; cannot write a table"
        raise DataFileError(msg)
    data = np.column_stack(arrays) if arrays else np.empty((0, 0))
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(
            p,
            data,
            delimiter=sep,
            header=sep.join(columns) if header else "",
            comments="",
            fmt=fmt,
        )
    except OSError as err:
        msg = f"{p}: cannot write output ({err.strerror})"
        raise DataFileError(msg) from err
    return p
