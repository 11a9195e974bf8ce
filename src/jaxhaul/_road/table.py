"""Tabulated road profiles read from CSV (and XLSX when openpyxl is installed)."""

from pathlib import Path

import numpy as np

from .._files import read_text
from .profiles import TableProfile


def read_profile_table(path: str | Path) -> TableProfile:
    """Read columns x [m], h [m] from a CSV (header row optional) or XLSX file."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"road table file not found: {path}")
    if path.suffix.lower() in (".xlsx", ".xlsm"):
        rows = _read_xlsx(path)
    else:
        rows = _read_csv(path)
    data = np.asarray(rows, dtype=float)
    if data.ndim != 2 or data.shape[1] < 2 or data.shape[0] < 2:
        raise ValueError(f"road table {path} needs at least 2 rows of two columns x, h")
    x, h = data[:, 0], data[:, 1]
    if not np.all(np.diff(x) > 0):
        raise ValueError(f"road table {path}: column x must be strictly increasing")
    return TableProfile(x, h)


def _read_csv(path: Path, columns: int = 2, what: str = "road", *, exact=False):
    """Rows of the first `columns` numbers of a CSV (`,`, `;` or tab; `#` comments; a header
    row allowed); `exact`: a row must have exactly `columns` cells. Errors name the line."""
    rows = []
    for number, line in enumerate(read_text(path, f"{what} table").splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.replace(";", ",").replace("\t", ",").split(",")]
        try:
            values = [float(c) for c in cells[:columns]]
        except ValueError:
            if rows:
                raise ValueError(f"{what} table {path}, line {number}: not {columns} numbers: "
                                 f"{line!r}")  # fmt: skip
            continue  # header row
        if len(values) < columns or (exact and len(cells) != columns):
            raise ValueError(f"{what} table {path}, line {number}: needs {columns} columns; got "
                             f"{len(cells)}")  # fmt: skip
        rows.append(values)
    return rows


def _read_xlsx(path: Path, columns: int = 2, what: str = "road") -> list[list[float]]:
    """The rows of the first sheet whose first `columns` cells are all numbers (header rows
    and notes are skipped)."""
    try:
        import openpyxl
    except ImportError as e:
        raise ValueError(f"reading XLSX {what} tables needs openpyxl: pip install openpyxl") from e
    if path.is_dir():
        raise ValueError(f"{what} table {path} is a folder, not a file")
    try:
        sheet = openpyxl.load_workbook(path, read_only=True, data_only=True).active
    except Exception as e:  # openpyxl raises zipfile, KeyError or its own for a broken file
        raise ValueError(f"{what} table {path} is not an XLSX workbook that can be read "
                         f"({type(e).__name__}: {e})") from e
    rows = []
    for row in sheet.iter_rows(values_only=True):
        cells = list(row[:columns])
        if len(cells) == columns and all(isinstance(c, int | float) for c in cells):
            rows.append([float(c) for c in cells])
    return rows
