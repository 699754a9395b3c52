"""The one place edtsim reaches into fmpy beyond its public API (fmpy 0.3; tested for).

Everything else in :mod:`edtsim.transports.fmu` uses fmpy's public interface: the
``FMU2Slave.fmi2*`` methods (which raise :class:`fmpy.fmi1.FMICallException` with the
status above ``fmi2Warning``), ``read_model_description``, ``extract`` and the SSP reader.

What fmpy 0.3 offers no hook for: its SSP simulator
(``fmpy.ssp.simulation.simulate_ssp``) sets every connector to 0.0 after instantiating the
FMUs, so the first ``fmi2DoStep`` of each FMU would see zero inputs.
:func:`simulate_ssp_seeded` runs that simulator with a hook called right after each FMU's
``instantiate_fmu`` (which ends with ``fmi2ExitInitializationMode``): ``simulate_ssp``
looks ``instantiate_fmu`` up as a module global, so this module swaps that global for the
duration of the call (and only then; not thread safe — fmpy's simulator is not either).

``tests/test_fmpy_compat.py`` checks the assumptions against the installed fmpy
(``instantiate_fmu``'s signature, that ``simulate_ssp`` calls it by global name,
``get_value``), so an fmpy upgrade that changes them fails there, by name.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import fmpy.ssp.simulation as _sim

#: the parameters of ``fmpy.ssp.simulation.instantiate_fmu`` this module relies on
INSTANTIATE_FMU_PARAMETERS = ("component", "ssp_unzipdir", "start_time", "stop_time", "parameter_set")


def ssp_get_value(component, name: str) -> Any:
    """The value of variable ``name`` of an instantiated SSP component (fmpy's own getter)."""
    return _sim.get_value(component, name)


def simulate_ssp_seeded(ssp_filename: str, after_instantiate: Callable[[Any], None], **options: Any):
    """``fmpy.ssp.simulation.simulate_ssp(ssp_filename, **options)`` with ``after_instantiate(component)``
    called after each FMU's instantiation and initialisation."""
    original = _sim.instantiate_fmu

    def instantiate(component, ssp_unzipdir, start_time, stop_time=None, parameter_set=None):
        original(component, ssp_unzipdir, start_time, stop_time, parameter_set)
        after_instantiate(component)

    _sim.instantiate_fmu = instantiate
    try:
        return _sim.simulate_ssp(ssp_filename, **options)
    finally:
        _sim.instantiate_fmu = original
