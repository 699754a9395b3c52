"""PyIRI's monthly coefficient files (CCIR, URSI, sporadic E), read without its line-by-line parser.

``PyIRI.main_library.read_ccir_ursi_coeff`` reads each ``(1X,4E15.8)`` line of the CCIR and URSI
files with ``fortranformat``, grows the array with one ``np.concatenate`` per line and reads the
Es file with ``np.fromfile``: ≈ 22 ms a month on the development machine (here ≈ 2.5 ms), twice
per ``IRI_density_1day`` (the month and the next), so
≈ 50 ms of every run that builds a day grid.  :func:`read_ccir_ursi_coeff` returns the very same
arrays — values, dtype (the CCIR file's short last line makes PyIRI's array ``object``: the
fields beyond its end read as ``None``, cut off afterwards), shapes and strides — from the four
15-character fields of each line: those of the complete lines converted at once by NumPy, the others by
``float`` (both the correctly rounded value of the decimal text, what ``fortranformat`` computes
for these fields: ``tests/test_pyiri_coefficients.py`` compares every month of the installed
PyIRI bit for bit).  A line of another layout, or a field neither reads, hands the call to
PyIRI's own function.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from types import ModuleType

import numpy as np

#: ``(1X,4E15.8)``: one blank, then four fields of 15 characters
_FIELD = 15
_FIELDS = 4
_LINE = 1 + _FIELD * _FIELDS


class _Layout(ValueError):
    """A coefficient line that is not of the expected layout (PyIRI's reader takes the call)."""


def _fields_of_line(line: str, values: list[float | None], path: str) -> None:
    """Append the four fields of one ``(1X,4E15.8)`` line to ``values``, as ``fortranformat`` reads
    them: ``None`` for a field beyond the end of the line, 0.0 for a blank one within it."""
    if len(line) > _LINE or (line and line[0] != " "):
        raise _Layout(path)
    for k in range(_FIELDS):
        field = line[1 + k * _FIELD : 1 + (k + 1) * _FIELD]
        if not field.strip():
            values.append(0.0 if field else None)
            continue
        if len(field) != _FIELD or "E" not in field.upper():
            raise _Layout(path)
        try:
            values.append(float(field))
        except ValueError:
            raise _Layout(path) from None


def _full_lines(data: bytes) -> np.ndarray | None:
    """The fields of the leading run of complete lines (61 characters, a blank first, ``\n``) as
    floats, one array for them all (NumPy's conversion of the 15-byte fields: the correctly rounded
    value, as ``float``), or None where a field is blank or lacks an exponent (the per-line reader
    then decides)."""
    n = len(data) // (_LINE + 1)
    rows = np.frombuffer(data, dtype=np.uint8, count=n * (_LINE + 1)).reshape(n, _LINE + 1)
    text = rows[:, 1:_LINE]
    if not (np.all(rows[:, 0] == ord(" ")) and np.all(rows[:, _LINE] == ord("\n"))):
        return None
    if np.any((text == ord("\n")) | (text == ord("\r"))):
        return None
    fields = text.reshape(n * _FIELDS, _FIELD)
    if not np.all(np.any((fields == ord("E")) | (fields == ord("e")), axis=1)):  # also: no blank field
        return None
    try:
        return np.ascontiguousarray(fields).view(f"S{_FIELD}").ravel().astype(float)
    except ValueError:
        return None


def _read_fixed(path: str) -> list[float | None] | np.ndarray:
    """Every field of a ``(1X,4E15.8)`` file in order (:func:`_fields_of_line`): the complete lines at
    once (:func:`_full_lines`, ≈ 4× faster), the rest line by line."""
    with open(path, "rb") as f:
        data = f.read()
    n = len(data) // (_LINE + 1)
    head = _full_lines(data) if n else None
    rest = data[n * (_LINE + 1) :] if head is not None else data
    values: list[float | None] = []
    lines = rest.decode("ascii").replace("\r\n", "\n").replace("\r", "\n").split("\n")  # text mode's lines
    for line in lines[:-1] if lines[-1] == "" else lines:
        _fields_of_line(line, values, path)
    if head is None:
        return values
    if not values:
        return head
    return [*head.tolist(), *values]


def _read_free(path: str) -> np.ndarray:
    """``np.fromfile(path, sep=" ")`` of a file of numbers (PyIRI's Es reader), 4× faster: NumPy's
    conversion of each whitespace-separated word (as bytes), correctly rounded as its text parser is."""
    with open(path, "rb") as f:
        words = f.read().split()
    try:
        return np.array(words, dtype=float)
    except ValueError:  # fromfile would stop at the word quietly: PyIRI's reader decides
        raise _Layout(path) from None


def _as_pyiri_array(values: list[float | None] | np.ndarray) -> np.ndarray:
    """The 1-D array PyIRI's ``np.concatenate`` loop makes of these values (``object`` once a field is blank)."""
    if isinstance(values, np.ndarray):
        return values
    if any(v is None for v in values):
        return np.array(values, dtype=object)
    return np.array(values, dtype=float)


def read_ccir_ursi_coeff(
    ml: ModuleType,
    mth: int,
    coeff_dir: str,
    output_deciles: bool = False,
    output_quartiles: bool | None = None,
    *,
    fallback: Callable[..., tuple] | None = None,
) -> tuple[np.ndarray, ...]:
    """``ml.read_ccir_ursi_coeff(mth, coeff_dir, output_deciles, output_quartiles)`` (``ml``:
    ``PyIRI.main_library``), the same arrays, with the coefficient files parsed here.

    ``fallback``: PyIRI's own reader (default ``ml.read_ccir_ursi_coeff``), called with the same
    arguments for what this reader leaves to it."""
    original = ml.read_ccir_ursi_coeff if fallback is None else fallback
    if output_quartiles is not None or not 1 <= int(mth) <= 12:  # its deprecation warning, its month error
        return original(mth, coeff_dir, output_deciles, output_quartiles)
    cm = str(mth + 10)
    try:
        ccir = _as_pyiri_array(_read_fixed(os.path.join(coeff_dir, "CCIR", "ccir" + cm + ".asc")))[0:-2]
        ursi = _as_pyiri_array(_read_fixed(os.path.join(coeff_dir, "URSI", "ursi" + cm + ".asc")))
        es = _read_free(os.path.join(coeff_dir, "Es", "Es" + cm + ".asc"))
    except _Layout:
        return original(mth, coeff_dir, output_deciles, output_quartiles)
    coef = ml.highest_power_of_extension()
    nj, nk = coef["nj"], coef["nk"]
    f2 = (nj["F0F2"], nk["F0F2"], 2)
    n_f2 = f2[0] * f2[1] * f2[2]
    fof2_ccir = np.reshape(ccir[0:n_f2], f2, order="F")
    fof2_ursi = np.reshape(ursi[0:n_f2], f2, order="F")
    m3000 = np.reshape(ccir[fof2_ccir.size : :], (nj["M3000"], nk["M3000"], 2), order="F")
    shape_e = (17, 76, 6)  # heights, terms, (upper, median, lower decile) × 2: the files' own layout
    skip = 60  # each Es file starts with 60 indexes
    es3 = np.reshape(es[skip : skip + shape_e[0] * shape_e[1] * shape_e[2]], shape_e, order="F")
    median = es3[:, :, 2:4][0 : nj["Es_median"], 0 : nk["Es_median"], :]
    if not output_deciles:
        return fof2_ccir, fof2_ursi, m3000, median
    upper = es3[:, :, 0:2][0 : nj["Es_upper"], 0 : nk["Es_upper"], :]
    lower = es3[:, :, 4:6][0 : nj["Es_lower"], 0 : nk["Es_lower"], :]
    return fof2_ccir, fof2_ursi, m3000, median, lower, upper
