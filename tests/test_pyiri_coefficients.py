"""The CCIR/URSI/Es coefficient reader gives PyIRI's own arrays, bit for bit, for every month."""

from __future__ import annotations

import numpy as np
import pytest

from components.models import pyiri_coefficients

PyIRI = pytest.importorskip("PyIRI")
ml = pytest.importorskip("PyIRI.main_library")


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Same dtype, shape, strides and values bit for bit (object arrays: their floats' bits)."""
    if a.dtype != b.dtype or a.shape != b.shape or a.strides != b.strides:
        return False
    fa, fb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return fa.tobytes() == fb.tobytes()


@pytest.mark.parametrize("deciles", [False, True])
@pytest.mark.parametrize("month", range(1, 13))
def test_every_month_is_pyiris_array_bit_for_bit(month: int, deciles: bool) -> None:
    ours = pyiri_coefficients.read_ccir_ursi_coeff(ml, month, PyIRI.coeff_dir, output_deciles=deciles)
    theirs = ml.read_ccir_ursi_coeff(month, PyIRI.coeff_dir, output_deciles=deciles)
    assert len(ours) == len(theirs) == (6 if deciles else 4)
    for k, (a, b) in enumerate(zip(ours, theirs)):
        assert _same(a, b), (month, k, a.dtype, b.dtype, a.strides, b.strides)


def test_a_file_of_another_layout_goes_to_pyiris_reader(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    for sub in ("CCIR", "URSI", "Es"):
        (tmp_path / sub).mkdir()
    src = PyIRI.coeff_dir
    for sub, name in (("CCIR", "ccir14.asc"), ("URSI", "ursi14.asc"), ("Es", "Es14.asc")):
        (tmp_path / sub / name).write_bytes(open(f"{src}/{sub}/{name}", "rb").read())
    text = (tmp_path / "CCIR" / "ccir14.asc").read_text()
    (tmp_path / "CCIR" / "ccir14.asc").write_text(text.replace("E", "D", 1))  # a Fortran D exponent
    calls = []
    original = ml.read_ccir_ursi_coeff
    monkeypatch.setattr(ml, "read_ccir_ursi_coeff", lambda *a: calls.append(a) or original(*a))
    out = pyiri_coefficients.read_ccir_ursi_coeff(ml, 4, str(tmp_path))
    assert len(calls) == 1 and len(out) == 4
    given = []
    out = pyiri_coefficients.read_ccir_ursi_coeff(ml, 4, str(tmp_path), fallback=lambda *a: given.append(a) or "it")
    assert out == "it" and given == [(4, str(tmp_path), False, None)] and len(calls) == 1
