"""SciPy's root finder and quadrature, imported on first use.

``scipy.optimize`` takes about 0.3 s to import, more than a tenth of a one-day run, and the
models that call it (the constant-power and constant-voltage operating points, the ion
emitter's inverse, the thermal and radiator equilibria, the static deflection) are not
reached by most runs.  The functions here import it when first called; after that the import
statement is a dictionary lookup.  Same functions, same arguments, same results.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def brentq(f: Callable[[float], float], a: float, b: float, **kwargs: Any) -> float:
    """``scipy.optimize.brentq``."""
    from scipy.optimize import brentq as _brentq  # lazy: 0.3 s of start-up that most runs never use

    return _brentq(f, a, b, **kwargs)


def quad(f: Callable[[float], float], a: float, b: float, **kwargs: Any) -> tuple[float, float]:
    """``scipy.integrate.quad``."""
    from scipy.integrate import quad as _quad  # lazy: scipy.integrate pulls in scipy.optimize's cost

    return _quad(f, a, b, **kwargs)
