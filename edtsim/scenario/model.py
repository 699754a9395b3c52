"""The scenario model: a parsed mapping → a validated, frozen, hashable :class:`Scenario`.

A scenario file has a few top-level fields and one section per component::

    name: baseline
    start: 1980-04-15T00:00:00Z      # ISO 8601, UTC; any epoch 1900–2030
    duration_days: 1                 # or duration_s / duration_h
    dt_s: 10
    master: gauss-seidel             # or jacobi
    record: true
    orbit:
      initial_altitude_km: 300       # declared parameter "initial_altitude" [m], suffix _km
      initial_inclination_deg: 1
    tether:
      length_km: 20

The keys of a component section are the component's declared parameter names (SI), or a
declared name plus a unit suffix (:data:`edtsim.units.SUFFIXES`) that is converted once, here, at the
boundary.  A suffix is accepted only onto a parameter whose declared unit is the suffix's
SI unit (``_deg`` only onto ``rad`` parameters).

Validation collects every problem before raising :class:`ScenarioError`: unknown keys (with a
"did you mean" hint), malformed values, the top-level ranges, and every
:class:`~components.contract.ParameterError` problem from constructing each component class,
each reported with the field path as written, the value and the allowed range.

Derived defaults (applied only where the user did not give the parameter):

* ``epoch_unix`` of every component that declares it, from ``start`` (never given by hand);
* the rules in :data:`DERIVED_DEFAULTS` (orbit drag area from the tether d·L, FLAG O2; the
  environment's latitude band from the orbit inclination).

``--set key=value`` overrides (:func:`parse_override`) use dotted paths
(``tether.length_km=15``, ``dt_s=5``) and replace any other spelling of the same parameter.
"""

from __future__ import annotations

import copy
import datetime as _dt
import difflib
import hashlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from components.constants import SECONDS_PER_DAY
from components.contract import (
    NS_PER_S,
    Component,
    EdtsimError,
    FieldProblem,
    Kind,
    ParameterError,
    RunContext,
    Signal,
)
from components.registry import component_classes
from edtsim.scenario.schema import (
    ANALYSIS_SECTION,
    DEFAULT_START,
    DURATION_KEYS,
    duration_of,
    parse_start,
    scenario_schema,
)
from edtsim.scenario.yamltext import parse_yaml_text
from edtsim.schema import validate
from edtsim.sizing import ANALYSIS_PARAMETERS
from edtsim.target import TARGET_SECTION, TargetSection, validate_target_section
from edtsim.units import (
    SUFFIXES,
    SUFFIXES_BY_LENGTH,
    Suffix,
    did_you_mean,
    finite_number,
    parse_number,
    suffixes_for_unit,
)

EPOCH_PARAMETER = "epoch_unix"
_UNIX_EPOCH = _dt.datetime(1970, 1, 1, tzinfo=_dt.UTC)


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------


class ScenarioError(EdtsimError, ValueError):
    """A scenario is invalid; :attr:`problems` lists every problem at once."""

    def __init__(self, problems: Sequence[FieldProblem], source: str | None = None):
        self.problems = list(problems)
        self.source = source
        where = f" {source}" if source else ""
        lines = "\n".join(f"  - {p}" for p in self.problems)
        n = len(self.problems)
        super().__init__(f"invalid scenario{where} ({n} problem{'s' if n != 1 else ''}):\n{lines}")


# --------------------------------------------------------------------------------------
# Derived defaults
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DerivedDefault:
    """``target = fn(*sources)`` when ``target`` is declared but not given.

    Targets and sources are ``"component.parameter"``; a rule whose target or sources are
    not declared by the loaded component classes is skipped.
    """

    target: str
    sources: tuple[str, ...]
    fn: Callable[..., Any]
    doc: str


def _drag_area(diameter: float, length: float) -> float:
    return diameter * length


def _band_from_inclination(inclination: float) -> float:
    # A circular orbit reaches geocentric latitudes |φ| ≤ i (≤ 180° − i when retrograde); the
    # environment's daily grids add one lattice step of margin and widen themselves if needed.
    return max(0.0, min(abs(inclination), math.pi - abs(inclination), 0.5 * math.pi))


#: The derived cross-component defaults, applied in this order.
DERIVED_DEFAULTS: tuple[DerivedDefault, ...] = (
    DerivedDefault(
        "orbit.drag_area",
        ("tether.diameter", "tether.length"),
        _drag_area,
        "orbit drag area A⊥ = tether diameter × length (FLAG O2: d·L, 40 m² for 2 mm × 20 km)",
    ),
    DerivedDefault(
        "environment.frame",
        ("orbit.frame",),
        str,
        "the environment's Sun uses the orbit's frame (thesis or inertial)",
    ),
    DerivedDefault(
        "environment.band_latitude",
        ("orbit.initial_inclination",),
        _band_from_inclination,
        "half-width of the environment's latitude band = the orbit inclination (180° − i if retrograde)",
    ),
)


# --------------------------------------------------------------------------------------
# The scenario
# --------------------------------------------------------------------------------------

ParamItems = tuple[tuple[str, Any], ...]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; every component parameter resolved to its SI value.

    Frozen and hashable (the parameters are stored as nested tuples).  :meth:`canonical`
    gives the plain-dict form that is echoed in ``summary.json``, written as
    ``scenario.yaml`` and hashed by :meth:`digest`; loading the canonical form again gives
    an equal scenario.
    """

    name: str
    description: str
    start: str
    epoch_unix: float
    duration_s: float
    dt_s: float
    master: str
    record: bool
    params: tuple[tuple[str, ParamItems], ...]
    analysis: ParamItems = ()
    #: design-point target (edtsim.design_point), normalised; () = none
    target: ParamItems = ()
    source: str | None = field(default=None, compare=False)

    # --- time ---------------------------------------------------------------------------

    @property
    def dt_ns(self) -> int:
        return int(round(self.dt_s * NS_PER_S))

    @property
    def duration_ns(self) -> int:
        return int(round(self.duration_s * NS_PER_S))

    @property
    def n_steps(self) -> int:
        """Macro steps: the run ends at the first step boundary at or after the duration."""
        return -(-self.duration_ns // self.dt_ns)

    @property
    def end_s(self) -> float:
        return self.n_steps * self.dt_ns / NS_PER_S

    # --- parameters ---------------------------------------------------------------------

    @property
    def components(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.params)

    def params_of(self, component: str) -> dict[str, Any]:
        """Every declared parameter of ``component`` (SI), ready for ``Cls(**params)``."""
        for name, items in self.params:
            if name == component:
                return dict(items)
        raise KeyError(f"scenario has no component {component!r}; it has {list(self.components)}")

    # --- canonical form -----------------------------------------------------------------

    def canonical(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "start": self.start,
            "duration_s": self.duration_s,
            "dt_s": self.dt_s,
            "master": self.master,
            "record": self.record,
        }
        for comp, items in self.params:
            out[comp] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in items if k != EPOCH_PARAMETER}
        if self.analysis:
            out[ANALYSIS_SECTION] = dict(self.analysis)
        if self.target:
            out[TARGET_SECTION] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.target}
        return out

    def analysis_params(self) -> dict[str, dict[str, Any]]:
        """``component → parameters`` plus the ``analysis`` overrides, for the SummaryAccumulator."""
        out = {name: dict(items) for name, items in self.params}
        if self.analysis:
            out[ANALYSIS_SECTION] = dict(self.analysis)
        return out

    # the texts of the canonical form, made once per scenario (a run writes and hashes them
    # several times: scenario.yaml, the recording's attachment and metadata, the summary)

    @cached_property
    def _json_text(self) -> str:
        return json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))

    @cached_property
    def _yaml_text(self) -> str:
        header = (
            f"# canonical form of scenario {self.name!r} (edtsim): every parameter in SI units,\n"
            f"# defaults and derived values included; epoch_unix of every component = start\n"
        )
        return header + yaml.safe_dump(self.canonical(), sort_keys=False, default_flow_style=False, width=100)

    def to_json(self) -> str:
        return self._json_text

    def to_yaml(self) -> str:
        return self._yaml_text

    def digest(self) -> str:
        """SHA-256 of the canonical JSON (key order independent): a cache key."""
        return hashlib.sha256(self._json_text.encode()).hexdigest()

    def with_overrides(self, overrides: Sequence[str], classes: Mapping[str, type[Component]] | None = None):
        """A new scenario: this one's canonical form with ``--set`` overrides applied."""
        return scenario_from_dict(self.canonical(), overrides=overrides, classes=classes, source=self.source)


def parse_override(text: str) -> tuple[tuple[str, ...], Any]:
    """``"tether.length_km=15"`` → ``(("tether", "length_km"), 15)``; the value is YAML."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError([FieldProblem("--set", text, "must be key=value, e.g. tether.length_km=15")])
    path = tuple(part.strip() for part in key.split("."))
    if any(not p for p in path) or len(path) > 2:
        raise ScenarioError([FieldProblem("--set", text, "key must be 'field' or 'component.parameter'")])
    try:
        parsed = parse_yaml_text(value) if value.strip() else ""
    except yaml.YAMLError:
        parsed = value
    return path, parsed


def _base_of(key: str, declared: Mapping[str, Signal]) -> tuple[str, Suffix | None] | None:
    """Resolve a section key to (declared parameter, suffix or None), or None if unknown."""
    if key in declared:
        return key, None
    for sfx in SUFFIXES_BY_LENGTH:
        if key.endswith(sfx.suffix):
            base = key[: -len(sfx.suffix)]
            if base in declared:
                unit = declared[base].unit
                for candidate in SUFFIXES:
                    if candidate.suffix == sfx.suffix and candidate.si_unit == unit:
                        return base, candidate
                return base, sfx  # suffix exists but does not fit this unit (reported later)
    return None


def _apply_overrides(raw: dict, overrides: Sequence[str], classes: Mapping[str, type[Component]]) -> None:
    problems: list[FieldProblem] = []
    for text in overrides:
        try:
            path, value = parse_override(text)
        except ScenarioError as exc:
            problems.extend(exc.problems)
            continue
        if len(path) == 1:
            key = path[0]
            if key in DURATION_KEYS:
                for other in DURATION_KEYS:
                    raw.pop(other, None)
            raw[key] = value
            continue
        comp, key = path
        section = raw.get(comp)
        if section is None:
            section = raw[comp] = {}
        if not isinstance(section, dict):
            problems.append(FieldProblem(comp, section, "must be a mapping of parameter: value"))
            continue
        cls = classes.get(comp)
        if cls is not None:
            declared = cls.parameters()
            resolved = _base_of(key, declared)
            if resolved is not None:
                for other in list(section):
                    other_resolved = _base_of(other, declared)
                    if other_resolved is not None and other_resolved[0] == resolved[0]:
                        del section[other]
        section[key] = value
    if problems:
        raise ScenarioError(problems)


_SHADOWED = " (the file's value, replaced by the command line: fix or remove it)"


def _shadowed_problems(raw: Mapping[str, Any], overrides: Sequence[str], classes) -> list[FieldProblem]:
    """Problems of the file's values that an override replaces: a bad value in a file is
    reported even when ``--set`` / ``--days`` hides it."""
    top: dict[str, Any] = {}
    problems: list[FieldProblem] = []
    for text in overrides:
        try:
            path, _ = parse_override(text)
        except ScenarioError:
            continue  # reported by _apply_overrides
        if len(path) == 1:
            keys = DURATION_KEYS if path[0] in DURATION_KEYS else (path[0],)
            top.update({k: raw[k] for k in keys if k in raw})
            continue
        comp, key = path
        section, cls = raw.get(comp), classes.get(comp)
        if not isinstance(section, Mapping) or cls is None:
            continue
        declared = cls.parameters()
        resolved = _base_of(key, declared)
        for other, value in section.items():
            other_resolved = _base_of(str(other), declared)
            if resolved is None or other_resolved is None or other_resolved[0] != resolved[0]:
                continue
            _, problem = _convert(declared[resolved[0]], value, other_resolved[1])
            if problem:
                problems.append(FieldProblem(f"{comp}.{other}", value, problem + _SHADOWED))
    if top:
        _, top_problems = validate(scenario_schema(tuple(classes)), {"name": "scenario", **top})
        problems += [FieldProblem(p.field, p.value, p.allowed + _SHADOWED) for p in top_problems if p.field in top]
    return problems


def _unknown_key_hint(key: str, declared: Mapping[str, Signal]) -> str:
    for sfx in SUFFIXES_BY_LENGTH:
        if key.endswith(sfx.suffix):
            base = key[: -len(sfx.suffix)]
            close = difflib.get_close_matches(base, list(declared), n=1, cutoff=0.6)
            if close:
                return f"; did you mean '{close[0]}{sfx.suffix}'?"
    return did_you_mean(key, list(declared))


def override_key_problem(key: str, classes: Mapping[str, type[Component]] | None = None) -> str | None:
    """Why a dotted ``--set`` key names no field of a scenario of ``classes`` (None: it names one).

    ``field`` is a top-level field; ``component.parameter`` a declared parameter (unit suffixes
    accepted), ``analysis.figure`` or ``target.key``; the text has a "did you mean" hint.
    """
    classes = component_classes() if classes is None else classes
    schema = scenario_schema(tuple(classes))
    sections = {c: list(cls.parameters()) for c, cls in classes.items()}
    sections[ANALYSIS_SECTION] = list(ANALYSIS_PARAMETERS)
    sections[TARGET_SECTION] = TargetSection.keys()
    top = [k for k in schema.keys() if k not in sections]
    head, _, rest = key.partition(".")
    if not rest:
        if key in top:
            return None
        kind = "a section, not a field: give section.parameter" if key in sections else "unknown scenario field"
        return kind + ("" if key in sections else did_you_mean(key, top))
    if head not in sections:
        return f"unknown section {head!r}" + did_you_mean(head, list(sections))
    if head in classes:
        declared = classes[head].parameters()
        resolved = _base_of(rest, declared)
        if resolved is None:
            return f"unknown parameter of {head}" + _unknown_key_hint(rest, declared)
        base, sfx = resolved
        if sfx is not None and sfx.si_unit != declared[base].unit:
            return f"suffix {sfx.suffix} does not fit {head}.{base} [{declared[base].unit or '—'}]"
        return None
    if rest not in sections[head]:
        return f"unknown {head} key" + did_you_mean(rest, sections[head])
    return None


def format_start(when: _dt.datetime) -> str:
    """Canonical ISO 8601 UTC text (``Z`` suffix, microseconds only when non-zero)."""
    fmt = "%Y-%m-%dT%H:%M:%S.%f" if when.microsecond else "%Y-%m-%dT%H:%M:%S"
    return when.strftime(fmt) + "Z"


def epoch_of(when: _dt.datetime) -> float:
    """Seconds since 1970-01-01T00:00:00Z (negative before 1970), exact to the microsecond."""
    delta = when - _UNIX_EPOCH
    return delta.days * SECONDS_PER_DAY + delta.seconds + delta.microseconds * 1e-6


def _convert(sig: Signal, value: Any, sfx: Suffix | None) -> tuple[Any, str | None]:
    """Apply a suffix conversion (and number coercion) to one value; (value, problem)."""
    if sig.kind in (Kind.STRING, Kind.BOOLEAN):
        if sfx is not None:
            return value, f"a unit suffix cannot apply to a {sig.kind.value} parameter"
        return value, None
    factor = 1.0 if sfx is None else sfx.factor
    if sig.is_vector:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            return value, f"must be a list of three numbers [{sig.unit}]"
        comps = [finite_number(v) for v in value]
        if any(c is None for c in comps):
            return value, f"must be a list of three finite numbers [{sig.unit}]"
        return tuple(c * factor for c in comps), None
    number = parse_number(value)
    if number is None:
        return value, f"must be a number [{sig.unit}]" if sig.unit else "must be a number"
    if not math.isfinite(number):  # NaN, ±inf, an integer beyond the float range
        return value, f"must be a finite number{_range_text(sig)}"
    if sfx is None and not isinstance(value, str):
        return value, None  # leave ints as ints: the contract checks integer parameters
    converted = number * factor
    if sig.kind is Kind.INTEGER and math.isfinite(converted) and converted == int(converted):
        return int(converted), None
    return converted, None


def _range_text(sig: Signal) -> str:
    """`` in [min, max] unit`` of a declared parameter (empty when unbounded)."""
    if sig.min is None and sig.max is None:
        return f" [{sig.unit}]" if sig.unit else ""
    lo = "-inf" if sig.min is None else f"{sig.min:g}"
    hi = "inf" if sig.max is None else f"{sig.max:g}"
    return f" in [{lo}, {hi}] {sig.unit if sig.unit != '1' else ''}".rstrip()


def scenario_from_dict(
    raw: Mapping[str, Any],
    overrides: Sequence[str] = (),
    classes: Mapping[str, type[Component]] | None = None,
    source: str | None = None,
) -> Scenario:
    """Validate a scenario given as a dict (parsed YAML); see the module docstring."""
    if classes is None:
        classes = component_classes()
    if not isinstance(raw, Mapping):
        raise ScenarioError([FieldProblem("scenario", raw, "must be a mapping of field: value")], source)
    raw = copy.deepcopy(dict(raw))
    shadowed = _shadowed_problems(raw, overrides, classes)
    try:
        _apply_overrides(raw, overrides, classes)
    except ScenarioError as exc:
        raise ScenarioError([*shadowed, *exc.problems], source) from None

    # --- top level and analysis: the file's schema (generated with one section per component) ---
    default_name = Path(source).stem if source else "scenario"
    top, problems = validate(scenario_schema(tuple(classes)), {"name": default_name, **raw})
    problems = [*shadowed, *problems]
    duration_s, _ = duration_of(raw)
    when = top.start if top is not None else None
    if when is None:
        when, _ = parse_start(raw.get("start", DEFAULT_START))

    # --- component sections: keys → SI values ---
    explicit: dict[str, dict[str, Any]] = {}
    spelled: dict[str, dict[str, tuple[str, Any]]] = {}  # comp → param → (key as written, value as written)
    for comp, cls in classes.items():
        section = raw.get(comp)
        explicit[comp] = {}
        spelled[comp] = {}
        if section is None:
            continue
        if not isinstance(section, Mapping):
            problems.append(FieldProblem(comp, section, "must be a mapping of parameter: value"))
            continue
        declared = cls.parameters()
        for key, value in section.items():
            path = f"{comp}.{key}"
            resolved = _base_of(str(key), declared)
            if resolved is None:
                problems.append(FieldProblem(path, value, "unknown parameter" + _unknown_key_hint(str(key), declared)))
                continue
            base, sfx = resolved
            sig = declared[base]
            if sfx is not None and sfx.si_unit != sig.unit:
                ok = [s.suffix for s in suffixes_for_unit(sig.unit)]
                allowed = f"suffix {sfx.suffix} converts to {sfx.si_unit}, but {comp}.{base} is in {sig.unit or '—'}"
                allowed += f"; use {base}" + (f" or one of {ok}" if ok else "")
                problems.append(FieldProblem(path, value, allowed))
                continue
            if base == EPOCH_PARAMETER:
                problems.append(FieldProblem(path, value, "is set from the top-level 'start'; give start instead"))
                continue
            if base in spelled[comp]:
                first = spelled[comp][base][0]
                problems.append(FieldProblem(path, value, f"{comp}.{base} is already given as {first}"))
                continue
            converted, problem = _convert(sig, value, sfx)
            if problem:
                problems.append(FieldProblem(path, value, problem))
                continue
            explicit[comp][base] = converted
            spelled[comp][base] = (path, value)

    # --- design-point target (edtsim.design_point) ---
    target: dict[str, Any] = {}
    if raw.get(TARGET_SECTION) is not None:
        target, target_problems = validate_target_section(raw[TARGET_SECTION])
        problems.extend(target_problems)

    # --- derived defaults ---
    epoch = epoch_of(when) if when is not None else epoch_of(parse_start(DEFAULT_START)[0])
    for comp, cls in classes.items():
        if EPOCH_PARAMETER in cls.parameters():
            explicit[comp][EPOCH_PARAMETER] = epoch

    def current(ref: str) -> Any:
        comp, par = ref.split(".")
        if par in explicit[comp]:
            return explicit[comp][par]
        return classes[comp].parameters()[par].start

    for rule in DERIVED_DEFAULTS:
        comp, par = rule.target.split(".")
        if not all(_declared(classes, r) for r in (rule.target, *rule.sources)):
            continue
        if par in explicit[comp]:
            continue
        try:
            explicit[comp][par] = rule.fn(*(current(r) for r in rule.sources))
        except (TypeError, ValueError, ArithmeticError):
            continue  # a bad source value is reported by the source's own validation

    # --- construct each component: collect ParameterError problems ---
    resolved_params: list[tuple[str, ParamItems]] = []
    for comp, cls in classes.items():
        try:
            instance = cls(**explicit[comp])
        except ParameterError as exc:
            for p in exc.problems:
                key, given_value = spelled[comp].get(p.field, (f"{comp}.{p.field}", p.value))
                value = given_value
                if given_value != p.value and not isinstance(given_value, str):
                    value = f"{given_value!r} (= {p.value!r} {cls.parameters().get(p.field, _NOSIG).unit})".strip()
                if p.field not in spelled[comp] and p.field in explicit[comp]:
                    key = f"{comp}.{p.field} (derived)"
                problems.append(FieldProblem(key, value, p.allowed))
            continue
        resolved_params.append((comp, tuple((k, instance.params[k]) for k in cls.parameters())))

    # --- what the models can run: each component's scenario-wide rules (components/) ---
    if not problems and top is not None:
        run = RunContext(float(duration_s), float(top.dt_s))
        problems.extend(_model_problems(classes, resolved_params, spelled, run))

    if problems:
        raise ScenarioError(problems, source)
    section = raw.get(ANALYSIS_SECTION) or {}
    figures = top.analysis.model_dump(exclude_unset=True) if top.analysis is not None else {}
    return Scenario(
        name=top.name,
        description=top.description,
        start=format_start(when),
        epoch_unix=epoch,
        duration_s=float(duration_s),
        dt_s=float(top.dt_s),
        master=top.master,
        record=top.record,
        params=tuple(resolved_params),
        analysis=tuple((key, figures[key]) for key in section if key in figures),
        target=tuple(target.items()),
        source=source,
    )


def _model_problems(classes, resolved_params, spelled, run: RunContext) -> list[FieldProblem]:
    """:meth:`Component.scenario_problems` of every class, fields shown as written in the file."""
    params = {comp: dict(items) for comp, items in resolved_params}
    problems = []
    for cls in classes.values():
        for p in cls.scenario_problems(params, run):
            comp, _, par = p.field.partition(".")
            key, value = spelled.get(comp, {}).get(par, (p.field, p.value))
            problems.append(FieldProblem(key, value, p.allowed))
    return problems


def model_notes(scenario: Scenario, classes: Mapping[str, type[Component]] | None = None) -> list[str]:
    """:meth:`Component.scenario_notes` of a valid scenario (e.g. an expected re-entry)."""
    classes = component_classes() if classes is None else classes
    params = {comp: dict(items) for comp, items in scenario.params}
    run = RunContext(scenario.duration_s, scenario.dt_s)
    return [note for cls in classes.values() for note in cls.scenario_notes(params, run)]


def _declared(classes: Mapping[str, type[Component]], ref: str) -> bool:
    comp, _, par = ref.partition(".")
    return comp in classes and par in classes[comp].parameters()


class _NoSignal:
    unit = ""


_NOSIG = _NoSignal()


