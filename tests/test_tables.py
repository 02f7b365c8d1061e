"""The one CSV table reader/writer: layout rules, row-numbered errors, round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshlab.errors import DataFileError
from sloshlab.tables import read_table, write_table


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "t.csv"
    p.write_text(text)
    return p


def test_separator_header_blank_lines_and_line_numbers(tmp_path: Path) -> None:
    p = _write(tmp_path, "\n# a comment\nt;x\n\n0;1.5\n1;2.5\n")
    tab = read_table(p, comment="#")
    assert tab.sep == ";" and tab.header == ("t", "x") and tab.first_line == 3
    assert tab.lines.tolist() == [5, 6]  # the editor's line numbers
    np.testing.assert_array_equal(tab.numbers(), [[0.0, 1.5], [1.0, 2.5]])
    assert tab.index(["X"]) == [1]


def test_headerless_file_and_forced_modes(tmp_path: Path) -> None:
    p = _write(tmp_path, "0,1\n2,3\n")
    assert read_table(p).header is None
    assert read_table(p, header="required").header == ("0", "1")
    with pytest.raises(DataFileError, match=r"t\.csv: .*no data rows"):
        read_table(_write(tmp_path, "0,1\n"), header="required")


@pytest.mark.parametrize(
    ("text", "kwargs", "match"),
    [
        ("", {}, "file is empty"),
        ("a,b\n1,2\n3\n", {}, r"row 3 has 1 columns but row 1 \(the header\) has 2"),
        ("1,2\n3\n", {}, "row 2 has 1 columns but row 1 has 2"),
        ("a,b\n1\n", {}, r"row 2 has 1 columns but row 1 \(the header\) has 2"),
        ("1;2;3\n", {"n_columns": (2,)}, "row 1 has 3 columns; expected 2"),
        ("a,b,c\n1,2\n", {"n_columns": (2,)}, r"row 1 \(the header\) has 3 names"),
        ("a,b\n1,2\n", {"min_rows": 2}, r"too few data rows \(1\)"),
    ],
)
def test_layout_errors_name_the_file_and_row(
    tmp_path: Path, text: str, kwargs: dict[str, object], match: str
) -> None:
    with pytest.raises(DataFileError, match=match) as info:
        read_table(_write(tmp_path, text), **kwargs)  # type: ignore[arg-type]
    assert "t.csv" in str(info.value)


def test_cell_errors_name_row_and_column(tmp_path: Path) -> None:
    tab = read_table(_write(tmp_path, "t,eta_mm\n0,1\n\n1,abc\n2,\n3,inf\n"))
    with pytest.raises(DataFileError, match=r"row 4, column eta_mm: 'abc' is not"):
        tab.numbers()
    with pytest.raises(DataFileError, match=r"row 4, column eta_mm: height 'abc'"):
        tab.column(1, what="height", missing=True)
    tab2 = read_table(_write(tmp_path, "0,1\n1,nan\n"))
    with pytest.raises(DataFileError, match=r"row 2, column 2 is nan"):
        tab2.numbers()
    assert np.isnan(tab2.column(1, missing=True)[1])
    with pytest.raises(DataFileError, match="cannot read"):
        read_table(tmp_path / "missing.csv")
    with pytest.raises(DataFileError, match="no header"):
        tab2.index(["t"])


@settings(max_examples=30, deadline=None)
@given(
    values=st.lists(
        st.tuples(
            st.floats(-1e6, 1e6, allow_nan=False), st.floats(-1e6, 1e6, allow_nan=False)
        ),
        min_size=1,
        max_size=20,
    ),
    sep=st.sampled_from([",", ";"]),
)
def test_write_then_read_round_trips_to_nine_digits(
    tmp_path_factory: pytest.TempPathFactory,
    values: list[tuple[float, float]],
    sep: str,
) -> None:
    a = np.array(values)
    p = write_table(
        tmp_path_factory.mktemp("w") / "sub" / "o.csv",
        {"t_s": a[:, 0], "eta_m": a[:, 1]},
        sep=sep,
    )
    tab = read_table(p)
    assert tab.header == ("t_s", "eta_m") and tab.sep == sep
    np.testing.assert_allclose(tab.numbers(), a, rtol=1e-8, atol=1e-300)


def test_write_refuses_unequal_columns(tmp_path: Path) -> None:
    with pytest.raises(DataFileError, match="unequal length"):
        write_table(tmp_path / "o.csv", {"a": [1.0, 2.0], "b": [1.0]})
