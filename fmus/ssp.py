"""SSP 1.0 export: the five FMUs as one system (``SystemStructure.ssd`` + ``resources/*.fmu``).

The package written by :func:`write_ssp` holds

* ``SystemStructure.ssd`` — one ``ssd:Component`` per FMU (``resources/<Name>.fmu``) with a
  typed ``ssd:Connector`` for every input and output scalar (units on Reals), one
  ``ssd:Connection`` per connected scalar (every input, derived from the declared
  ``source`` of the component signals, or from ``connections``), system-level
  ``ssd:ParameterBinding``s with the scenario's parameter values and (optionally) the
  consistent inputs at t0, under hierarchical names (``orbit.initial_altitude``,
  ``environment.r_eci[1]``; FMU variable names, see :mod:`fmus.slave`), the
  ``ssd:Units`` used, a ``ssd:DefaultExperiment`` (start/stop time) and an annotation
  ``org.edtsim.experiment`` with the macro step and the master algorithm (SSP 1.0 has no
  step-size attribute);
* ``resources/<Name>.fmu`` — the FMUs themselves.

Only the standard library and the component declarations are used.
"""

from __future__ import annotations

import math
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from components.contract import Causality, Component
from edtwire.layout import layout
from fmus.modeldescription import unit_definition
from fmus.slave import ScalarVar, scalar_variable, scalar_variables

NS_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
NS_SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
NS_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS_EDTSIM = "urn:edtsim:ssp-annotation:1"
EXPERIMENT_ANNOTATION = "org.edtsim.experiment"

for _prefix, _ns in (("ssd", NS_SSD), ("ssc", NS_SSC), ("ssv", NS_SSV), ("edtsim", NS_EDTSIM)):
    ET.register_namespace(_prefix, _ns)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def enumeration_name(component: str, v: ScalarVar) -> str:
    """Name of a string choice's enumeration in the SSD's ``Enumerations`` (``tether.anode_model``)."""
    return f"{component}.{v.signal.name}"


def _fmi_type_element(parent: ET.Element, component: str, v: ScalarVar) -> None:
    if v.fmi_type == "Enumeration":
        attrib = {"name": enumeration_name(component, v)}
    else:
        attrib = {"unit": v.signal.unit} if v.fmi_type == "Real" and v.signal.unit else {}
    ET.SubElement(parent, _q(NS_SSC, v.fmi_type), attrib)


def declared_connections(classes: Mapping[str, type[Component]]) -> list[tuple[str, str, str, str]]:
    """``(consumer, input, producer, output)`` of every input, from its declared ``source``."""
    out = []
    for consumer, cls in classes.items():
        for sig in cls.input_signals().values():
            producer, _, output = sig.source.partition(".")
            out.append((consumer, sig.name, producer, output))
    return out


def _value_element(parent: ET.Element, v: ScalarVar, value: Any) -> None:
    t = v.fmi_type
    if t == "Real":
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f"parameter {v.name}: {x} cannot be written to an SSV file")
        attrib = {"value": repr(x)}
        if v.signal.unit:
            attrib["unit"] = v.signal.unit
    elif t == "Integer":
        attrib = {"value": str(int(value))}
    elif t == "Boolean":
        attrib = {"value": "true" if value else "false"}
    else:  # String, or an Enumeration by its item name (SSV 1.0)
        attrib = {"value": str(value)}
    ET.SubElement(parent, _q(NS_SSV, t), attrib)


def _binding(
    bindings: ET.Element,
    set_name: str,
    values_by_component: Mapping[str, Mapping[str, Any]],
    causality: Causality,
    classes: Mapping[str, type[Component]],
) -> None:
    pb = ET.SubElement(bindings, _q(NS_SSD, "ParameterBinding"))
    pv = ET.SubElement(pb, _q(NS_SSD, "ParameterValues"))
    pset = ET.SubElement(pv, _q(NS_SSV, "ParameterSet"), {"version": "1.0", "name": set_name})
    plist = ET.SubElement(pset, _q(NS_SSV, "Parameters"))
    for comp, values in values_by_component.items():
        if comp not in classes:
            raise ValueError(f"{causality.value} values given for unknown component {comp!r}")
        cls = classes[comp]
        declared = cls.signals(causality)
        unknown = [name for name in values if name not in declared]
        if unknown:
            raise ValueError(f"{comp}.{unknown[0]} is not a {causality.value} of {cls.__name__}")
        slots = layout([declared[name] for name in values])
        for slot, value in zip(slots.slots, slots.flatten(values)):
            v = scalar_variable(cls, slot)
            p = ET.SubElement(plist, _q(NS_SSV, "Parameter"), {"name": f"{comp}.{v.name}"})
            _value_element(p, v, value)


def system_structure(
    classes: Mapping[str, type[Component]],
    fmu_names: Mapping[str, str],
    *,
    parameters: Mapping[str, Mapping[str, Any]] | None = None,
    connections: Iterable[tuple[str, str, str, str]] | None = None,
    name: str = "edtsim",
    description: str = "",
    parameter_set_name: str = "scenario",
    initial_inputs: Mapping[str, Mapping[str, Any]] | None = None,
    start_time: float = 0.0,
    stop_time: float | None = None,
    step_size: float | None = None,
    master: str | None = "jacobi",
) -> bytes:
    """The ``SystemStructure.ssd`` document (UTF-8 bytes).

    Every component has a connector for each input and output scalar and for each parameter
    scalar the ``parameters`` bind (``kind="parameter"``); string choices are SSP
    Enumerations, defined once in the SSD's ``Enumerations``.  ``master`` is the master
    algorithm the annotation states: the FMUs of :func:`edtsim`'s export are configured for a
    Jacobi master (``docs/fmu.md``).

    ``fmu_names`` maps component name → FMU file name inside ``resources/``.
    ``parameters`` maps component name → ``{parameter: value}`` (declared names, SI).
    ``initial_inputs`` maps component name → ``{input: value at t0}``: the inputs each
    component is initialised with by the edtsim master (see docs/fmu.md); they go into a
    second binding, ``<parameter_set_name>-initial-inputs``, as start values of the FMU
    inputs, so that any importer initialises the system consistently.
    """
    svars = {comp: scalar_variables(cls) for comp, cls in classes.items()}
    root = ET.Element(_q(NS_SSD, "SystemStructureDescription"), {"version": "1.0", "name": name})
    system = ET.SubElement(root, _q(NS_SSD, "System"), {"name": name})
    if description:
        system.set("description", description)

    # parameter bindings (system level, hierarchical names component.variable)
    bindings = ET.Element(_q(NS_SSD, "ParameterBindings"))
    for set_name, values, causality in (
        (parameter_set_name, parameters, Causality.PARAMETER),
        (f"{parameter_set_name}-initial-inputs", initial_inputs, Causality.INPUT),
    ):
        if values:
            _binding(bindings, set_name, values, causality, classes)
    if len(bindings):
        system.append(bindings)

    # components
    elements = ET.SubElement(system, _q(NS_SSD, "Elements"))
    for comp in classes:
        c = ET.SubElement(
            elements,
            _q(NS_SSD, "Component"),
            {"name": comp, "type": "application/x-fmu-sharedlibrary", "source": f"resources/{fmu_names[comp]}"},
        )
        conns = ET.SubElement(c, _q(NS_SSD, "Connectors"))
        bound = set((parameters or {}).get(comp, {}))
        for v in svars[comp]:
            if v.signal.causality is Causality.PARAMETER and v.signal.name not in bound:
                continue
            k = ET.SubElement(conns, _q(NS_SSD, "Connector"), {"name": v.name, "kind": v.causality})
            _fmi_type_element(k, comp, v)

    # connections, scalar by scalar
    links = list(connections) if connections is not None else declared_connections(classes)
    cx = ET.SubElement(system, _q(NS_SSD, "Connections"))
    problems = []
    for consumer, inp, producer, out in links:
        if consumer not in classes or producer not in classes:
            problems.append(f"{consumer}.{inp} ← {producer}.{out}: unknown component")
            continue
        ins = [v for v in svars[consumer] if v.signal.causality is Causality.INPUT and v.signal.name == inp]
        outs = [v for v in svars[producer] if v.signal.causality is Causality.OUTPUT and v.signal.name == out]
        if not ins or not outs or len(ins) != len(outs):
            problems.append(f"{consumer}.{inp} ← {producer}.{out}: no matching input/output scalars")
            continue
        for a, b in zip(outs, ins):
            ET.SubElement(
                cx,
                _q(NS_SSD, "Connection"),
                {"startElement": producer, "startConnector": a.name, "endElement": consumer, "endConnector": b.name},
            )
    if problems:
        raise ValueError("cannot connect the SSP system:\n" + "\n".join(f"  - {p}" for p in problems))

    # enumerations of the string choices that have a connector
    enums = [
        (enumeration_name(comp, v), v.signal.choices)
        for comp in classes
        for v in svars[comp]
        if v.fmi_type == "Enumeration" and v.signal.name in set((parameters or {}).get(comp, {}))
    ]
    if enums:
        ee = ET.SubElement(root, _q(NS_SSD, "Enumerations"))
        for ename, choices in enums:
            en = ET.SubElement(ee, _q(NS_SSC, "Enumeration"), {"name": ename})
            for k, item in enumerate(choices, start=1):
                ET.SubElement(en, _q(NS_SSC, "Item"), {"name": str(item), "value": str(k)})

    # units
    units = sorted({v.signal.unit for vs in svars.values() for v in vs if v.fmi_type == "Real" and v.signal.unit})
    if units:
        ue = ET.SubElement(root, _q(NS_SSD, "Units"))
        for unit in units:
            u = ET.SubElement(ue, _q(NS_SSC, "Unit"), {"name": unit})
            ET.SubElement(u, _q(NS_SSC, "BaseUnit"), unit_definition(unit).base_unit_attrib())

    # default experiment (+ the step size and master, which SSP 1.0 cannot state)
    de_attrib = {"startTime": repr(float(start_time))}
    if stop_time is not None:
        de_attrib["stopTime"] = repr(float(stop_time))
    de = ET.SubElement(root, _q(NS_SSD, "DefaultExperiment"), de_attrib)
    if step_size is not None or master is not None:
        ann = ET.SubElement(ET.SubElement(de, _q(NS_SSD, "Annotations")), _q(NS_SSC, "Annotation"))
        ann.set("type", EXPERIMENT_ANNOTATION)
        exp = {}
        if step_size is not None:
            exp["stepSize"] = repr(float(step_size))
        if master is not None:
            exp["master"] = master
        ET.SubElement(ann, _q(NS_EDTSIM, "Experiment"), exp)

    return parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ", encoding="UTF-8")


def write_ssp(
    path: str | Path,
    fmu_paths: Mapping[str, str | Path],
    classes: Mapping[str, type[Component]],
    **ssd_options: Any,
) -> Path:
    """Write the SSP package ``path`` (``.ssp`` zip) with the FMUs and ``SystemStructure.ssd``.

    ``ssd_options`` are those of :func:`system_structure` (parameters, connections, times …).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = {comp: Path(p).name for comp, p in fmu_paths.items()}
    missing = [comp for comp in classes if comp not in fmu_paths]
    if missing:
        raise ValueError(f"no FMU given for {missing}")
    ssd = system_structure(classes, names, **ssd_options)
    tmp = path.with_name(path.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for comp in classes:
            z.write(fmu_paths[comp], f"resources/{names[comp]}")
    tmp.replace(path)
    return path
