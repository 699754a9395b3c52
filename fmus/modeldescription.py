"""Post-process pythonfmu's ``modelDescription.xml`` into a complete, self-describing one.

pythonfmu 0.7 writes variables without ``unit``/``min``/``max``, no ``UnitDefinitions`` or
``TypeDefinitions`` and no ``ModelStructure/InitialUnknowns`` (so ``fmpy validate``
complains).  :func:`complete_model_description` adds, from the component's declarations:

* ``UnitDefinitions``: one ``Unit`` per unit string used by a Real variable, with its
  ``BaseUnit`` SI exponents (kg, m, s, A, K, mol, cd, rad) and factor, from the table of
  the declared units (:data:`UNITS`);
* ``TypeDefinitions``: one ``SimpleType`` per quantity (``Length``, ``Velocity``,
  ``MagneticFluxDensity`` …) and a ``declaredType`` + ``unit`` on every Real variable;
* ``min``/``max`` of parameters and inputs where declared (outputs keep their documented
  range in the description only, so an importer never rejects a computed value);
* start values written with ``repr`` (shortest round-trip form: exact doubles);
* ``ModelStructure/InitialUnknowns``: every output (all are ``initial="calculated"``).
  No ``dependencies`` are stated: importers then assume every output depends on every
  input, which is true of the algebraic outputs and conservative for the integrated ones;
* a deterministic GUID, the model version and the ``DefaultExperiment``.

Nothing here depends on pythonfmu: the input is the XML text.
"""

from __future__ import annotations

import math
import re
import uuid
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from components.contract import Causality, Component, Kind, Signal
from fmus.slave import ScalarVar, enum_value, scalar_variables

BASE_DIMS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class UnitError(ValueError):
    """A declared unit string is not in :data:`UNITS`."""


@dataclass(frozen=True)
class Unit:
    """One declared unit: its quantity (the FMI ``SimpleType``) and its FMI ``BaseUnit``."""

    quantity: str
    #: SI base-unit exponents in :data:`BASE_DIMS` order
    exps: tuple[int, ...]
    factor: float = 1.0

    def base_unit_attrib(self) -> dict[str, str]:
        attrib = {d: str(e) for d, e in zip(BASE_DIMS, self.exps) if e}
        if self.factor != 1.0:
            attrib["factor"] = repr(self.factor)
        return attrib


def _unit(quantity: str, factor: float = 1.0, **exps: int) -> Unit:
    return Unit(quantity, tuple(exps.get(d, 0) for d in BASE_DIMS), factor)


#: Every unit string the components declare, in SI base units (SI brochure, 9th ed., table 4).
#: Exactly the declared ones: ``tests/test_fmu_build.py`` fails on a declared unit missing
#: here and on an entry no signal uses.  A new unit is one line.
UNITS: dict[str, Unit] = {
    "1": _unit("Dimensionless"),
    "1/K": _unit("ThermalExpansionCoefficient", K=-1),
    "A": _unit("ElectricCurrent", A=1),
    "A.m": _unit("CurrentMoment", m=1, A=1),
    "A/m2": _unit("CurrentDensity", m=-2, A=1),
    "J": _unit("Energy", kg=1, m=2, s=-2),
    "J/(kg.K)": _unit("SpecificHeatCapacity", m=2, s=-2, K=-1),
    "J/kg": _unit("SpecificEnergy", m=2, s=-2),
    "K": _unit("ThermodynamicTemperature", K=1),
    "N": _unit("Force", kg=1, m=1, s=-2),
    "T": _unit("MagneticFluxDensity", kg=1, s=-2, A=-1),
    "V": _unit("Voltage", kg=1, m=2, s=-3, A=-1),
    "W": _unit("Power", kg=1, m=2, s=-3),
    "W/m2": _unit("Irradiance", kg=1, s=-3),
    "h": _unit("Time", 3600.0, s=1),
    "kg": _unit("Mass", kg=1),
    "kg/m2": _unit("AreaDensity", kg=1, m=-2),  # ballistic coefficient m/(C_D A)
    "kg/m3": _unit("Density", kg=1, m=-3),
    "kg/s": _unit("MassFlowRate", kg=1, s=-1),
    "m": _unit("Length", m=1),
    "m-3": _unit("NumberDensity", m=-3),
    "m/s": _unit("Velocity", m=1, s=-1),
    "m2": _unit("Area", m=2),
    "ohm": _unit("Resistance", kg=1, m=2, s=-3, A=-2),
    "rad": _unit("Angle", rad=1),
    "rad/s": _unit("AngularVelocity", s=-1, rad=1),
    "s": _unit("Time", s=1),
    "sfu": _unit("SpectralFluxDensity", 1e-22, kg=1, s=-2),  # solar flux unit, 1e-22 W m-2 Hz-1
    "yr": _unit("Time", 365.25 * 86400.0, s=1),  # Julian year
}


def unit_definition(unit: str) -> Unit:
    """The :data:`UNITS` entry of a declared unit string."""
    try:
        return UNITS[unit]
    except KeyError:
        raise UnitError(f"unit {unit!r} is not in fmus.modeldescription.UNITS (known: {sorted(UNITS)})") from None


# --------------------------------------------------------------------------------------
# The post-processing
# --------------------------------------------------------------------------------------


def _fmt(value: Any, fmi_type: str) -> str:
    if fmi_type == "Real":
        return repr(float(value))
    if fmi_type == "Boolean":
        return "true" if value else "false"
    return str(int(value)) if fmi_type == "Integer" else str(value)


def enumeration_type_name(sig: Signal) -> str:
    """``TypeDefinitions`` name of a string choice's Enumeration type (its parameter name)."""
    return sig.name


def _range_attrib(v: ScalarVar) -> dict[str, str]:
    sig = v.signal
    if sig.causality is Causality.OUTPUT or sig.kind not in (Kind.REAL, Kind.INTEGER):
        return {}
    attrib = {}
    if sig.min is not None and math.isfinite(sig.min):
        attrib["min"] = _fmt(sig.min, v.fmi_type)
    if sig.max is not None and math.isfinite(sig.max):
        attrib["max"] = _fmt(sig.max, v.fmi_type)
    return attrib


def deterministic_guid(source_hash: str, model_name: str) -> str:
    """GUID derived from the build's source hash: same sources, same GUID."""
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"edtsim-fmu:{model_name}:{source_hash}")) + "}"


def complete_model_description(
    xml_text: str | bytes,
    cls: type[Component],
    *,
    guid: str | None = None,
    version: str | None = None,
    default_experiment: Mapping[str, float] | None = None,
    co_simulation: Mapping[str, bool] | None = None,
    generation_tool: str | None = None,
    starts: list[Any] | None = None,
    description: str | None = None,
) -> bytes:
    """Return the completed ``modelDescription.xml`` (UTF-8 bytes) for component ``cls``.

    ``starts``: the start value of every scalar variable, in value-reference order (default:
    the declared ones; :func:`fmus.slave.start_values`); ``description`` replaces the model's."""
    root = ET.fromstring(xml_text)
    svars = scalar_variables(cls)
    mv = root.find("ModelVariables")
    elements = mv.findall("ScalarVariable")
    if [e.get("name") for e in elements] != [v.name for v in svars]:
        raise ValueError(f"{cls.name}: modelDescription variables do not match the declared signals")

    if guid is not None:
        root.set("guid", guid)
    if version is not None:
        root.set("version", version)
    if generation_tool is not None:
        root.set("generationTool", generation_tool)
    if description is not None:
        root.set("description", description)
    if starts is None:
        starts = [v.start for v in svars]
    cs = root.find("CoSimulation")
    for key, value in (co_simulation or {}).items():
        cs.set(key, "true" if value else "false")

    # units and types of the Real variables
    units: dict[str, Unit] = {}
    for v in svars:
        if v.fmi_type == "Real" and v.signal.unit:
            try:
                units.setdefault(v.signal.unit, unit_definition(v.signal.unit))
            except UnitError as exc:
                raise UnitError(f"{cls.name}.{v.signal.name}: {exc}") from None
    type_names: dict[str, str] = {}
    used: dict[str, str] = {}
    for unit in sorted(units):
        q = units[unit].quantity
        name = q if q not in used else f"{q}_{re.sub(r'[^A-Za-z0-9]+', '_', unit)}"
        used[name] = unit
        type_names[unit] = name

    enums = [v.signal for v in svars if v.fmi_type == "Enumeration"]
    for tag in ("UnitDefinitions", "TypeDefinitions"):
        old = root.find(tag)
        if old is not None:
            root.remove(old)
    pos = list(root).index(cs) + 1
    if units:
        ud = ET.Element("UnitDefinitions")
        for unit in sorted(units):
            u = ET.SubElement(ud, "Unit", name=unit)
            ET.SubElement(u, "BaseUnit", units[unit].base_unit_attrib())
        root.insert(pos, ud)
        pos += 1
    if units or enums:
        td = ET.Element("TypeDefinitions")
        for unit in sorted(units):
            st = ET.SubElement(td, "SimpleType", name=type_names[unit])
            ET.SubElement(st, "Real", quantity=units[unit].quantity, unit=unit)
        for sig in enums:  # a string choice: one Item per choice, valued 1, 2, … in declaration order
            st = ET.SubElement(td, "SimpleType", name=enumeration_type_name(sig), description=sig.description)
            en = ET.SubElement(st, "Enumeration")
            for k, item in enumerate(sig.choices, start=1):
                ET.SubElement(en, "Item", name=str(item), value=str(k))
        root.insert(pos, td)

    for e, v, start in zip(elements, svars, starts):
        e.set("description", v.description)
        written = "Integer" if v.fmi_type == "Enumeration" else v.fmi_type  # pythonfmu writes an Integer
        typed = e.find(written)
        if typed is None:
            raise ValueError(f"{cls.name}.{v.name}: expected a {written} element")
        attrib = dict(typed.attrib)
        typed.attrib.clear()
        if v.fmi_type == "Enumeration":
            typed.tag = "Enumeration"
            typed.set("declaredType", enumeration_type_name(v.signal))
            attrib["start"] = enum_value(v.signal, start)
        if v.fmi_type == "Real" and v.signal.unit:
            typed.set("declaredType", type_names[v.signal.unit])
            typed.set("unit", v.signal.unit)
        for key, value in _range_attrib(v).items():
            typed.set(key, value)
        if "start" in attrib:
            typed.set("start", str(attrib["start"]) if v.fmi_type == "Enumeration" else _fmt(start, v.fmi_type))
        for key, value in attrib.items():
            if key not in ("start",) and key not in typed.attrib:
                typed.set(key, value)

    # ModelStructure: Outputs (already there) and InitialUnknowns
    ms = root.find("ModelStructure")
    for tag in ("Outputs", "Derivatives", "InitialUnknowns"):
        old = ms.find(tag)
        if old is not None:
            ms.remove(old)
    out_idx = [str(i + 1) for i, v in enumerate(svars) if v.signal.causality is Causality.OUTPUT]
    if out_idx:
        outs = ET.SubElement(ms, "Outputs")
        for i in out_idx:
            ET.SubElement(outs, "Unknown", index=i)
        inits = ET.SubElement(ms, "InitialUnknowns")
        for i in out_idx:
            ET.SubElement(inits, "Unknown", index=i)

    if default_experiment:
        old = root.find("DefaultExperiment")
        if old is not None:
            root.remove(old)
        de = ET.Element("DefaultExperiment", {k: repr(float(x)) for k, x in default_experiment.items()})
        root.insert(list(root).index(mv), de)

    for e in root.iter():
        if e.text is not None and not e.text.strip():
            e.text = None
        if e.tail is not None and not e.tail.strip():
            e.tail = None
    text = ET.tostring(root, encoding="unicode")
    return parseString(text).toprettyxml(indent="  ", encoding="UTF-8")


def rewrite_in_fmu(
    fmu_path: Path,
    transform,
    *,
    rename: Mapping[str, str] | None = None,
    add: Mapping[str, bytes] | None = None,
) -> None:
    """Rewrite an FMU zip in one pass: ``modelDescription.xml`` → ``transform(old_bytes)``,
    members renamed by ``rename`` (old → new name), members of ``add`` written (replacing any
    of the same name)."""
    fmu_path = Path(fmu_path)
    rename, add = dict(rename or {}), dict(add or {})
    with zipfile.ZipFile(fmu_path) as zin:
        items = [(info, zin.read(info.filename)) for info in zin.infolist()]
    missing = sorted(set(rename) - {info.filename for info, _ in items})
    if missing:
        raise ValueError(f"{fmu_path.name} has no member {', '.join(missing)}")
    tmp = fmu_path.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zout:
        for info, data in items:
            name = rename.get(info.filename, info.filename)
            if name in add:
                continue
            if name == "modelDescription.xml":
                data = transform(data)
            zinfo = zipfile.ZipInfo(name, date_time=info.date_time)
            zinfo.external_attr, zinfo.compress_type = info.external_attr, zipfile.ZIP_DEFLATED
            zout.writestr(zinfo, data)
        for name, data in add.items():
            zinfo = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            zinfo.external_attr, zinfo.compress_type = 0o100755 << 16, zipfile.ZIP_DEFLATED
            zout.writestr(zinfo, data)
    tmp.replace(fmu_path)
