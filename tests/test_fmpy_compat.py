"""What edtsim assumes of fmpy and pythonfmu beyond their public API, checked against the
installed versions: an upgrade that changes one of them fails here, by name.

* fmpy: :mod:`edtsim.transports.fmu` calls the public ``FMU2Slave.fmi2*`` methods and relies
  on them raising ``FMICallException`` with ``function`` and ``status``; its per-step calls
  take the FMI functions from the library fmpy loaded, ``FMU2Slave.dll``
  (``tests/test_fmu_transport.py::test_per_step_calls_are_the_fmus_own_functions``).
* pythonfmu 0.7: :class:`fmus.slave.EdtSlave` implements the FMU state through the
  underscore hooks ``Fmi2Slave`` defines for it (its C layer calls them by name).
"""

from __future__ import annotations

import inspect

import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from pythonfmu import Fmi2Slave  # noqa: E402

from fmus.slave import EdtSlave  # noqa: E402


@pytest.mark.parametrize(
    "method",
    [
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2DoStep",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2SetReal",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2Terminate",
        "fmi2FreeInstance",
    ],
)
def test_fmu2slave_has_the_fmi_functions_the_handle_calls(method):
    params = list(inspect.signature(getattr(FMU2Slave, method)).parameters)
    assert params[:2] == ["self", "c"], (method, params)


def test_a_failed_fmi_call_raises_fmi_call_exception_with_function_and_status():
    exc = FMICallException(function="fmi2DoStep", status=4)
    assert (exc.function, exc.status) == ("fmi2DoStep", 4)


@pytest.mark.parametrize("hook", ["_get_fmu_state", "_set_fmu_state", "_fmu_state_to_bytes", "_fmu_state_from_bytes"])
def test_pythonfmu_state_hooks_exist_and_edtslave_overrides_them(hook):
    base = getattr(Fmi2Slave, hook)
    ours = getattr(EdtSlave, hook)
    assert ours is not base
    assert len(inspect.signature(base).parameters) == len(inspect.signature(ours).parameters)
