"""Post-process pythonfmu's ``modelDescription.xml`` into a complete, self-describing one.

pythonfmu 0.7 writes variables without ``unit``/``min``/``max``, no ``UnitDefinitions`` or
``TypeDefinitions`` and no ``ModelStructure/InitialUnknowns`` (so ``fmpy validate``
complains).  :func:`complete_model_description` adds, from the component's declarations:

* ``UnitDefinitions``: one ``Unit`` per unit string used by a Real variable, with its
  ``BaseUnit`` SI exponents (kg, m, s, A, K, mol, cd, rad) and factor/offset
  (:func:`parse_unit`);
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

from components.contract import Causality, Component, Kind
from fmus.slave import ScalarVar, scalar_variables

BASE_DIMS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class UnitError(ValueError):
    """A declared unit string cannot be expressed in SI base units."""


@dataclass(frozen=True)
class SIUnit:
    """A unit as SI base-unit exponents, a factor and an offset (FMI ``BaseUnit``)."""

    exps: tuple[int, ...] = (0,) * 8
    factor: float = 1.0
    offset: float = 0.0

    def __mul__(self, other: SIUnit) -> SIUnit:
        return SIUnit(tuple(a + b for a, b in zip(self.exps, other.exps)), self.factor * other.factor)

    def __pow__(self, n: int) -> SIUnit:
        return SIUnit(tuple(a * n for a in self.exps), self.factor**n)

    def base_unit_attrib(self) -> dict[str, str]:
        attrib = {d: str(e) for d, e in zip(BASE_DIMS, self.exps) if e}
        if self.factor != 1.0:
            attrib["factor"] = repr(self.factor)
        if self.offset != 0.0:
            attrib["offset"] = repr(self.offset)
        return attrib


def _u(kg=0, m=0, s=0, A=0, K=0, mol=0, cd=0, rad=0, factor=1.0) -> SIUnit:
    return SIUnit((kg, m, s, A, K, mol, cd, rad), factor)


#: unit symbols (no prefix) -> SI
_SYMBOLS: dict[str, SIUnit] = {
    "1": _u(),
    "kg": _u(kg=1),
    "g": _u(kg=1, factor=1e-3),
    "m": _u(m=1),
    "s": _u(s=1),
    "A": _u(A=1),
    "K": _u(K=1),
    "mol": _u(mol=1),
    "cd": _u(cd=1),
    "rad": _u(rad=1),
    "sr": _u(rad=2),
    "deg": _u(rad=1, factor=math.pi / 180.0),
    "min": _u(s=1, factor=60.0),
    "h": _u(s=1, factor=3600.0),
    "d": _u(s=1, factor=86400.0),
    "day": _u(s=1, factor=86400.0),
    "yr": _u(s=1, factor=365.25 * 86400.0),  # Julian year
    "Hz": _u(s=-1),
    "N": _u(kg=1, m=1, s=-2),
    "Pa": _u(kg=1, m=-1, s=-2),
    "J": _u(kg=1, m=2, s=-2),
    "W": _u(kg=1, m=2, s=-3),
    "Wh": _u(kg=1, m=2, s=-2, factor=3600.0),
    "C": _u(A=1, s=1),
    "V": _u(kg=1, m=2, s=-3, A=-1),
    "Ohm": _u(kg=1, m=2, s=-3, A=-2),
    "ohm": _u(kg=1, m=2, s=-3, A=-2),
    "Ω": _u(kg=1, m=2, s=-3, A=-2),
    "S": _u(kg=-1, m=-2, s=3, A=2),
    "F": _u(kg=-1, m=-2, s=4, A=2),
    "H": _u(kg=1, m=2, s=-2, A=-2),
    "T": _u(kg=1, s=-2, A=-1),
    "Wb": _u(kg=1, m=2, s=-2, A=-1),
    "eV": _u(kg=1, m=2, s=-2, factor=1.602176634e-19),
    "sfu": _u(kg=1, s=-2, factor=1e-22),  # solar flux unit, 1e-22 W m-2 Hz-1
}
_PREFIXES = {"G": 1e9, "M": 1e6, "k": 1e3, "c": 1e-2, "m": 1e-3, "u": 1e-6, "µ": 1e-6, "n": 1e-9, "p": 1e-12}
_PREFIXABLE = {"g", "m", "s", "A", "K", "N", "Pa", "J", "W", "Wh", "C", "V", "Ohm", "Ω", "T", "Wb", "eV", "Hz"}
_FACTOR_RE = re.compile(r"^([A-Za-zΩµ]+|1)(?:\^?(-?\d+))?$")

#: quantity names for the SimpleTypes of the common units
QUANTITIES: dict[str, str] = {
    "m": "Length",
    "m2": "Area",
    "m3": "Volume",
    "m/s": "Velocity",
    "m/s2": "Acceleration",
    "s": "Time",
    "h": "Time",
    "kg": "Mass",
    "kg/s": "MassFlowRate",
    "kg/m3": "Density",
    "rad": "Angle",
    "rad/s": "AngularVelocity",
    "N": "Force",
    "J": "Energy",
    "J/kg": "SpecificEnergy",
    "Wh/kg": "SpecificEnergy",
    "W": "Power",
    "W/m2": "Irradiance",
    "V": "Voltage",
    "A": "ElectricCurrent",
    "A/m2": "CurrentDensity",
    "A.m": "CurrentMoment",
    "Ohm": "Resistance",
    "Ohm/m": "ResistancePerLength",
    "T": "MagneticFluxDensity",
    "K": "ThermodynamicTemperature",
    "m-3": "NumberDensity",
    "1": "Dimensionless",
    "1/K": "ThermalExpansionCoefficient",
    "J/(kg.K)": "SpecificHeatCapacity",
    "ohm": "Resistance",
    "yr": "Time",
    "sfu": "SpectralFluxDensity",
}


def parse_unit(unit: str) -> SIUnit:
    """SI form of a declared unit string.

    Grammar: factors joined by ``.``, ``*`` or a space, divided by ``/`` (every factor after
    a ``/`` is in the denominator); a factor is a symbol with an optional SI prefix and an
    optional integer exponent (``m2``, ``m-3``, ``s^-1``).  ``"1"`` is dimensionless;
    parentheses group a denominator (``J/(kg.K)``).
    ``degC`` is kelvin with offset 273.15.
    """
    text = unit.strip()
    if not text:
        raise UnitError("empty unit string has no SI form")
    if text == "degC":
        return SIUnit(_u(K=1).exps, 1.0, 273.15)
    if re.search(r"\)\s*[^/\s)]", text) or "((" in text:
        raise UnitError(f"unit {unit!r}: only one level of parentheses, right after '/', is understood")
    parts = text.replace("(", "").replace(")", "").split("/")
    result = _u()
    for n, part in enumerate(parts):
        sign = 1 if n == 0 else -1
        for factor in re.split(r"[.* ]+", part.strip()):
            if not factor:
                raise UnitError(f"unit {unit!r}: empty factor")
            result = result * (_factor(unit, factor) ** sign)
    return result


def _factor(unit: str, text: str) -> SIUnit:
    m = _FACTOR_RE.match(text)
    if not m:
        raise UnitError(f"unit {unit!r}: cannot read factor {text!r}")
    sym, exp = m.group(1), int(m.group(2) or 1)
    if sym in _SYMBOLS:
        base = _SYMBOLS[sym]
    elif len(sym) > 1 and sym[0] in _PREFIXES and sym[1:] in _PREFIXABLE:
        b = _SYMBOLS[sym[1:]]
        base = SIUnit(b.exps, b.factor * _PREFIXES[sym[0]])
    else:
        raise UnitError(f"unit {unit!r}: unknown symbol {sym!r}; known: {sorted(_SYMBOLS)} with SI prefixes")
    return base**exp


def quantity_of(unit: str) -> str:
    """Quantity name of a unit (table above; otherwise derived from the unit text)."""
    if unit in QUANTITIES:
        return QUANTITIES[unit]
    token = re.sub(r"[^A-Za-z0-9]+", "_", unit.replace("/", "_per_")).strip("_")
    return f"Quantity_{token}"


# --------------------------------------------------------------------------------------
# The post-processing
# --------------------------------------------------------------------------------------


def _fmt(value: Any, fmi_type: str) -> str:
    if fmi_type == "Real":
        return repr(float(value))
    if fmi_type == "Boolean":
        return "true" if value else "false"
    return str(int(value)) if fmi_type == "Integer" else str(value)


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
) -> bytes:
    """Return the completed ``modelDescription.xml`` (UTF-8 bytes) for component ``cls``."""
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
    cs = root.find("CoSimulation")
    for key, value in (co_simulation or {}).items():
        cs.set(key, "true" if value else "false")

    # units and types of the Real variables
    units: dict[str, SIUnit] = {}
    for v in svars:
        if v.fmi_type == "Real" and v.signal.unit:
            try:
                units.setdefault(v.signal.unit, parse_unit(v.signal.unit))
            except UnitError as exc:
                raise UnitError(f"{cls.name}.{v.signal.name}: {exc}") from None
    type_names: dict[str, str] = {}
    used: dict[str, str] = {}
    for unit in sorted(units):
        q = quantity_of(unit)
        name = q if q not in used else f"{q}_{re.sub(r'[^A-Za-z0-9]+', '_', unit)}"
        used[name] = unit
        type_names[unit] = name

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
        td = ET.Element("TypeDefinitions")
        for unit in sorted(units):
            st = ET.SubElement(td, "SimpleType", name=type_names[unit])
            ET.SubElement(st, "Real", quantity=quantity_of(unit), unit=unit)
        root.insert(pos, ud)
        root.insert(pos + 1, td)

    for e, v in zip(elements, svars):
        e.set("description", v.description)
        typed = e.find(v.fmi_type)
        if typed is None:
            raise ValueError(f"{cls.name}.{v.name}: expected a {v.fmi_type} element")
        attrib = dict(typed.attrib)
        typed.attrib.clear()
        if v.fmi_type == "Real" and v.signal.unit:
            typed.set("declaredType", type_names[v.signal.unit])
            typed.set("unit", v.signal.unit)
        for key, value in _range_attrib(v).items():
            typed.set(key, value)
        if "start" in attrib:
            typed.set("start", _fmt(v.start, v.fmi_type))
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
