"""The model file (TOML): its reader and its writer, one module, so that what is written reads back the same.

``read_model_file`` / ``parse_model_text`` parse a file key by key (docs/model_and_simulation.md, "Model file")
into ``ModelContents`` (its tables: ``Parameter``, ``Body``, ``Connection``, ``Source``, ...); errors
(``ModelFileError``) name the file and the key. ``toolkit.model.load_model`` builds the ``Model`` from them and
checks its conditioning. ``model_toml`` writes a model as a file that reads back to an equal model (its
parameter values with any overrides applied), and ``sources_toml`` the ``[[sources]]`` table that
``toolkit.sines.source_toml`` appends for a sine fit.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from harvib.base.errors import HarvibError
from toolkit.ranges import ParameterRange, RangeError, range_problem

MAX_MODEL_BYTES = 1 << 20  # a model file is a few kB; anything above 1 MiB is not one

GROUND_TRACKS = ("left_track", "right_track", "fixed")

_STIFFNESS_UNITS = {"N/m"}
_DAMPING_UNITS = {"N*s/m", "N·s/m", "Ns/m", "N s/m"}
_UNIT_KIND = {u: "stiffness" for u in _STIFFNESS_UNITS} | {u: "damping" for u in _DAMPING_UNITS}
_UNIT_KIND |= {"kg": "mass", "kg*m^2": "inertia", "kg·m²": "inertia", "m": "length", "N": "force"}


# Physically meaningful ranges per unit kind (values outside are typos or crafted files): below 1 g no body of a
# harvester, above 1e12 N/m no spring (a steel bar's axial stiffness is ~1e9 N/m), and so on.
PHYSICAL_RANGE = {
    "mass": (1e-3, 1e7),
    "inertia": (1e-6, 1e8),
    "stiffness": (0.0, 1e12),
    "damping": (0.0, 1e10),
    "length": (0.0, 1e3),
    "force": (0.0, 1e9),
}
_UNIT_SYMBOL = {
    "mass": "kg",
    "inertia": "kg·m²",
    "stiffness": "N/m",
    "damping": "N·s/m",
    "length": "m",
    "force": "N",
}


def physical_problem(kind: str, value: float) -> str | None:
    """Why ``value`` is not a plausible ``kind`` (mass, stiffness, ...) of a machine, or None."""
    low, high = PHYSICAL_RANGE.get(kind, (-math.inf, math.inf))
    unit = _UNIT_SYMBOL.get(kind, "")
    if kind == "length":
        value = abs(value)
    if value < low:
        return f"{value:g} {unit} is below {low:g} {unit}, not a physical {kind} of a machine"
    if value > high:
        return f"{value:g} {unit} is above {high:g} {unit}, not a physical {kind} of a machine"
    return None


class ModelFileError(HarvibError):
    """A model file is malformed; the message names the file and the key."""

    def __init__(self, source: str, key: str, problem: str):
        self.source, self.key, self.problem = source, key, problem
        super().__init__(f"{source}: {key}: {problem}")


@dataclass(frozen=True, kw_only=True)
class Parameter:
    """A named number of the model (e.g. ``k4``, N/m); a ``range`` marks it tunable."""

    name: str
    value: float
    unit: str
    description: str = ""
    range: ParameterRange | None = None

    @property
    def tunable(self) -> bool:
        return self.range is not None

    @property
    def low(self) -> float | None:
        return None if self.range is None else self.range.low

    @property
    def high(self) -> float | None:
        return None if self.range is None else self.range.high

    @property
    def scale(self) -> str:
        return "linear" if self.range is None else self.range.scale


@dataclass(frozen=True, kw_only=True)
class Body:
    """A rigid body with a heave DOF and optionally pitch and roll DOFs (paper symbols)."""

    name: str
    mass_kg: float
    heave: str
    pitch: str | None = None
    roll: str | None = None
    pitch_inertia_kg_m2: float | None = None
    roll_inertia_kg_m2: float | None = None
    description: str = ""


@dataclass(frozen=True, kw_only=True)
class Attachment:
    """One end of a connection: a point on a body, or the ground (a road track or fixed)."""

    body: str | None = None
    ground: str | None = None
    longitudinal_m: float = 0.0
    lateral_m: float = 0.0
    rotations_relative_to: str | None = None


@dataclass(frozen=True, kw_only=True)
class Connection:
    """A spring-damper between two attachments; deflection = z(b) - z(a)."""

    name: str
    a: Attachment
    b: Attachment
    stiffness: str | float
    damping: str | float


@dataclass(frozen=True, kw_only=True)
class SineTerm:
    amplitude: float
    frequency_hz: float
    phase_rad: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Source:
    """An internal excitation F(t) = sum A sin(2 pi f (t - t_ref) + phase) on a body's heave (paper 2.1.1)."""

    name: str
    body: str
    terms: tuple[SineTerm, ...]
    unit: str = "N"
    longitudinal_m: float = 0.0
    lateral_m: float = 0.0
    phase_reference_s: float = 0.0  # the phases hold at t = phase_reference_s (a fit's window start)

    def phase_at_zero(self, term: SineTerm) -> float:
        """The term's phase at t = 0: φ − 2π f t_ref."""
        return term.phase_rad - 2 * np.pi * term.frequency_hz * self.phase_reference_s

    def force(self, t: np.ndarray) -> np.ndarray:
        """F(t) = Σ A sin(2π f (t − t_ref) + φ), t in s on the simulation's (= the recording's) clock."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for term in self.terms:
            out += term.amplitude * np.sin(
                2 * np.pi * term.frequency_hz * (t - self.phase_reference_s) + term.phase_rad
            )
        return out


@dataclass(frozen=True, kw_only=True)
class ModelContents:
    """What a model file says, parsed and checked key by key (``toolkit.model.Model`` is built from it)."""

    name: str
    description: str
    bodies: tuple[Body, ...]
    connections: tuple[Connection, ...]
    sources: tuple[Source, ...]
    parameters: Mapping[str, Parameter]
    text: str
    source_path: str


# ------------------------------------------------------------------------ reading
def read_model_file(path: str | Path) -> ModelContents:
    """Read and validate a model file; errors name the file and the key.

    Only a regular file is opened (a FIFO or ``/dev/zero`` is refused before any read), and at most
    ``MAX_MODEL_BYTES`` are read."""
    path = Path(path)
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise ModelFileError(
                str(path), "(file)", "not a regular file (a device, FIFO or folder); give a .toml file"
            )
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # swapped between stat and open
                raise ModelFileError(str(path), "(file)", "not a regular file")
            raw = fh.read(MAX_MODEL_BYTES + 1)
    except OSError as exc:
        raise ModelFileError(str(path), "(file)", f"cannot be read: {exc.strerror}") from None
    if len(raw) > MAX_MODEL_BYTES:
        raise ModelFileError(
            str(path), "(file)", f"larger than {MAX_MODEL_BYTES // 1024} KiB; not a model file"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelFileError(
            str(path), "(file)", f"not UTF-8 text (byte {exc.start}: {raw[exc.start : exc.start + 1]!r})"
        ) from None
    return parse_model_text(text, source=str(path))


def parse_model_text(text: str, source: str = "<model text>") -> ModelContents:
    if len(text) > MAX_MODEL_BYTES:
        raise ModelFileError(source, "(file)", f"larger than {MAX_MODEL_BYTES // 1024} KiB; not a model file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(source, "(syntax)", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise ModelFileError(source, "(syntax)", "tables or arrays nested too deeply") from None
    return _Parser(source).model(data, text)


class _Parser:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, problem: str):
        raise ModelFileError(self.source, key, problem)

    def table(self, obj: Any, key: str, allowed: set[str], required: set[str]) -> dict:
        if not isinstance(obj, dict):
            self.fail(key, f"expected a table, got {type(obj).__name__}")
        for k in obj:
            if k not in allowed:
                self.fail(f"{key}.{k}", f"unknown key; expected one of {sorted(allowed)}")
        for k in sorted(required - set(obj)):
            self.fail(f"{key}.{k}", "missing")
        return obj

    def number(
        self,
        obj: dict,
        key: str,
        path: str,
        *,
        positive=False,
        nonneg=False,
        default=None,
        kind: str | None = None,
    ) -> float:
        if key not in obj:
            if default is None:
                self.fail(f"{path}.{key}", "missing")
            return default
        v = obj[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(f"{path}.{key}", f"expected a finite number, got {v!r}")
        if positive and v <= 0:
            self.fail(f"{path}.{key}", f"must be positive, got {v}")
        if nonneg and v < 0:
            self.fail(f"{path}.{key}", f"must not be negative, got {v}")
        problem = physical_problem(kind, float(v)) if kind else None
        if problem:
            self.fail(f"{path}.{key}", problem)
        return float(v)

    def string(self, obj: dict, key: str, path: str, default: str | None = None) -> str:
        v = obj.get(key, default)
        if v is None:
            self.fail(f"{path}.{key}", "missing")
        if not isinstance(v, str):
            self.fail(f"{path}.{key}", f"expected a string, got {v!r}")
        return v

    def model(self, data: dict, text: str) -> ModelContents:
        self.table(
            data,
            "(top level)",
            {"model", "bodies", "connections", "sources", "parameters"},
            {"model", "bodies", "connections"},
        )
        meta = self.table(data["model"], "model", {"name", "description", "reference"}, {"name"})
        params = self.parameters(data.get("parameters", {}))
        bodies = self.bodies(data["bodies"])
        body_names = {b.name for b in bodies}
        connections = self.connections(data["connections"], body_names, params)
        sources = self.sources(data.get("sources", []), body_names)
        model = ModelContents(
            name=self.string(meta, "name", "model"),
            description=str(meta.get("description", "")),
            bodies=bodies,
            connections=connections,
            sources=sources,
            parameters=MappingProxyType(params),
            text=text,
            source_path=self.source,
        )
        self.check_parameters_used(model)
        return model

    def parameters(self, obj: Any) -> dict[str, Parameter]:
        if not isinstance(obj, dict):
            self.fail("parameters", "expected a table of NAME = { value, unit, ... }")
        out = {}
        for name, p in obj.items():
            path = f"parameters.{name}"
            self.table(p, path, {"value", "unit", "description", "range", "scale"}, {"value", "unit"})
            unit = self.string(p, "unit", path)
            if unit not in _UNIT_KIND:
                self.fail(f"{path}.unit", f"unknown unit {unit!r}; expected one of {sorted(_UNIT_KIND)}")
            value = self.number(p, "value", path, nonneg=True, kind=_UNIT_KIND[unit])
            scale = self.string(p, "scale", path, default="linear")
            span = None
            if "range" in p:
                r = p["range"]
                if (
                    not isinstance(r, list)
                    or len(r) != 2
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in r)
                ):
                    self.fail(f"{path}.range", f"expected [low, high], got {r!r}")
                try:
                    span = ParameterRange(name=name, low=r[0], high=r[1], scale=scale)
                except RangeError as exc:
                    self.fail(f"{path}.scale" if "scale" in str(exc) else f"{path}.range", str(exc))
                problem = physical_problem(_UNIT_KIND[unit], span.high)
                if problem:
                    self.fail(f"{path}.range", f"high end {problem}")
            elif "scale" in p:
                self.fail(f"{path}.scale", "a scale needs a range = [low, high] to apply to")
            out[name] = Parameter(
                name=name, value=value, unit=unit, description=str(p.get("description", "")), range=span
            )
        return out

    def bodies(self, obj: Any) -> tuple[Body, ...]:
        if not isinstance(obj, list) or not obj:
            self.fail("bodies", "expected a non-empty array of [[bodies]] tables")
        out, dofs = [], set()
        for i, b in enumerate(obj):
            path = f"bodies[{i}]"
            self.table(
                b,
                path,
                {
                    "name",
                    "description",
                    "mass_kg",
                    "heave",
                    "pitch",
                    "roll",
                    "pitch_inertia_kg_m2",
                    "roll_inertia_kg_m2",
                },
                {"name", "mass_kg", "heave"},
            )
            name = self.string(b, "name", path)
            path = f"bodies.{name}"
            if any(x.name == name for x in out):
                self.fail(path, "duplicate body name")
            mass = self.number(b, "mass_kg", path, positive=True, kind="mass")
            kw = {}
            for rot in ("pitch", "roll"):
                if rot in b:
                    kw[rot] = self.string(b, rot, path)
                    kw[f"{rot}_inertia_kg_m2"] = self.number(
                        b, f"{rot}_inertia_kg_m2", path, positive=True, kind="inertia"
                    )
                elif f"{rot}_inertia_kg_m2" in b:
                    self.fail(f"{path}.{rot}_inertia_kg_m2", f"given but the body has no {rot} DOF")
            heave = self.string(b, "heave", path)
            for d in [heave, kw.get("pitch"), kw.get("roll")]:
                if d is None:
                    continue
                if d in dofs:
                    self.fail(path, f"DOF name {d!r} used twice")
                dofs.add(d)
            out.append(
                Body(name=name, mass_kg=mass, heave=heave, description=str(b.get("description", "")), **kw)
            )
        return tuple(out)

    def value_ref(self, c: dict, key: str, path: str, params: dict[str, Parameter], kind: str) -> str | float:
        if key not in c:
            self.fail(f"{path}.{key}", "missing")
        v = c[key]
        if isinstance(v, str):
            if v not in params:
                self.fail(f"{path}.{key}", f"refers to unknown parameter {v!r}")
            if _UNIT_KIND[params[v].unit] != kind:
                self.fail(
                    f"{path}.{key}", f"parameter {v!r} has unit {params[v].unit!r}, expected a {kind} unit"
                )
            return v
        return self.number(c, key, path, nonneg=True, kind=kind)

    def attachment(self, obj: Any, path: str, body_names: set[str]) -> Attachment:
        self.table(
            obj, path, {"body", "ground", "longitudinal_m", "lateral_m", "rotations_relative_to"}, set()
        )
        if ("body" in obj) == ("ground" in obj):
            self.fail(path, "expected exactly one of body = NAME or ground = " + "|".join(GROUND_TRACKS))
        if "ground" in obj:
            ground = self.string(obj, "ground", path)
            if ground not in GROUND_TRACKS:
                self.fail(f"{path}.ground", f"expected one of {GROUND_TRACKS}, got {ground!r}")
            return Attachment(ground=ground)
        body = self.string(obj, "body", path)
        if body not in body_names:
            self.fail(f"{path}.body", f"unknown body {body!r}; bodies: {sorted(body_names)}")
        rel = obj.get("rotations_relative_to")
        if rel is not None and rel not in body_names:
            self.fail(f"{path}.rotations_relative_to", f"unknown body {rel!r}")
        return Attachment(
            body=body,
            rotations_relative_to=rel,
            longitudinal_m=self.number(obj, "longitudinal_m", path, default=0.0),
            lateral_m=self.number(obj, "lateral_m", path, default=0.0),
        )

    def connections(
        self, obj: Any, body_names: set[str], params: dict[str, Parameter]
    ) -> tuple[Connection, ...]:
        if not isinstance(obj, list) or not obj:
            self.fail("connections", "expected a non-empty array of [[connections]] tables")
        out = []
        for i, c in enumerate(obj):
            path = f"connections[{i}]"
            self.table(
                c,
                path,
                {"name", "a", "b", "stiffness", "damping"},
                {"name", "a", "b", "stiffness", "damping"},
            )
            name = self.string(c, "name", path)
            path = f"connections.{name}"
            if any(x.name == name for x in out):
                self.fail(path, "duplicate connection name")
            a = self.attachment(c["a"], f"{path}.a", body_names)
            b = self.attachment(c["b"], f"{path}.b", body_names)
            if a.body is None and b.body is None:
                self.fail(path, "both ends are ground; one must be a body")
            if a.body is not None and a.body == b.body:
                self.fail(
                    path,
                    f"both ends are on body {a.body!r}: a connection from a body to itself exerts no "
                    "force; connect it to another body or to the ground",
                )
            out.append(
                Connection(
                    name=name,
                    a=a,
                    b=b,
                    stiffness=self.value_ref(c, "stiffness", path, params, "stiffness"),
                    damping=self.value_ref(c, "damping", path, params, "damping"),
                )
            )
        return tuple(out)

    def sources(self, obj: Any, body_names: set[str]) -> tuple[Source, ...]:
        if not isinstance(obj, list):
            self.fail("sources", "expected an array of [[sources]] tables")
        out = []
        for i, s in enumerate(obj):
            path = f"sources[{i}]"
            self.table(
                s,
                path,
                {
                    "name",
                    "body",
                    "terms",
                    "unit",
                    "description",
                    "longitudinal_m",
                    "lateral_m",
                    "phase_reference_s",
                },
                {"name", "body", "terms"},
            )
            name = self.string(s, "name", path)
            path = f"sources.{name}"
            body = self.string(s, "body", path)
            if body not in body_names:
                self.fail(f"{path}.body", f"unknown body {body!r}; bodies: {sorted(body_names)}")
            unit = self.string(s, "unit", path, default="N")
            if unit != "N":
                self.fail(f"{path}.unit", f"expected 'N' (a force), got {unit!r}")
            if not isinstance(s["terms"], list):
                self.fail(f"{path}.terms", "expected an array of { amplitude, frequency_hz, phase_rad }")
            terms = []
            for j, t in enumerate(s["terms"]):
                tp = f"{path}.terms[{j}]"
                self.table(t, tp, {"amplitude", "frequency_hz", "phase_rad"}, {"amplitude", "frequency_hz"})
                frequency = self.number(t, "frequency_hz", tp, nonneg=True)
                if range_problem("frequency_hz", frequency):
                    self.fail(
                        f"{tp}.frequency_hz", f"{frequency:g} Hz: {range_problem('frequency_hz', frequency)}"
                    )
                terms.append(
                    SineTerm(
                        amplitude=self.number(t, "amplitude", tp),
                        frequency_hz=frequency,
                        phase_rad=self.number(t, "phase_rad", tp, default=0.0),
                    )
                )
            out.append(
                Source(
                    name=name,
                    body=body,
                    unit=unit,
                    terms=tuple(terms),
                    longitudinal_m=self.number(s, "longitudinal_m", path, default=0.0),
                    lateral_m=self.number(s, "lateral_m", path, default=0.0),
                    phase_reference_s=self.number(s, "phase_reference_s", path, default=0.0),
                )
            )
        return tuple(out)

    def check_parameters_used(self, model: ModelContents) -> None:
        used = {v for c in model.connections for v in (c.stiffness, c.damping) if isinstance(v, str)}
        for name, p in model.parameters.items():
            if p.tunable and name not in used:
                self.fail(f"parameters.{name}", "has a range but no connection uses it")


# ------------------------------------------------------------------------ writing
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_string(value: str) -> str:
    """A TOML basic string (JSON string escapes are valid TOML escapes)."""
    return json.dumps(str(value), ensure_ascii=False)


def _key(name: str) -> str:
    return name if _BARE_KEY.match(name) else toml_string(name)


def _value(v: Any) -> str:
    """A TOML value: a string, a finite number (repr round-trips a float), or a flat inline table."""
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if not math.isfinite(v):
            raise ValueError(f"{v!r}: a model file holds finite numbers only")
        return repr(float(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"{type(v).__name__}: not a model file value")


def _table(header: str, fields: dict[str, Any]) -> list[str]:
    return [header] + [f"{_key(k)} = {_value(v)}" for k, v in fields.items() if v is not None]


def _parameter(p: Parameter) -> dict[str, Any]:
    out: dict[str, Any] = {"value": p.value, "unit": p.unit}
    if p.description:
        out["description"] = p.description
    if p.range is not None:
        out["range"] = [p.range.low, p.range.high]
        if p.range.scale != "linear":
            out["scale"] = p.range.scale
    return out


def _body(b: Body) -> dict[str, Any]:
    return {"name": b.name, "description": b.description or None, "mass_kg": b.mass_kg, "heave": b.heave,
            "pitch": b.pitch, "pitch_inertia_kg_m2": b.pitch_inertia_kg_m2,
            "roll": b.roll, "roll_inertia_kg_m2": b.roll_inertia_kg_m2}  # fmt: skip


def _attachment(a: Attachment) -> dict[str, Any]:
    if a.ground is not None:
        return {"ground": a.ground}
    out: dict[str, Any] = {"body": a.body, "longitudinal_m": a.longitudinal_m, "lateral_m": a.lateral_m}
    if a.rotations_relative_to is not None:
        out["rotations_relative_to"] = a.rotations_relative_to
    return out


def _ref(v: str | float) -> str | float:
    return v if isinstance(v, str) else float(v)


def sources_toml(source: Source, *, description: str = "", term_notes: tuple[str, ...] = ()) -> list[str]:
    """The lines of one ``[[sources]]`` table; ``term_notes[i]`` (if given) is a comment after term i."""
    lines = _table(
        "[[sources]]",
        {"name": source.name, "body": source.body, "unit": source.unit, "description": description or None,
         "longitudinal_m": source.longitudinal_m or None, "lateral_m": source.lateral_m or None,
         "phase_reference_s": float(source.phase_reference_s)},
    )  # fmt: skip
    lines.append("terms = [")
    for i, t in enumerate(source.terms):
        note = term_notes[i] if i < len(term_notes) and term_notes[i] else ""
        term = {"amplitude": t.amplitude, "frequency_hz": t.frequency_hz, "phase_rad": t.phase_rad}
        lines.append(f"  {_value(term)},{'  # ' + note if note else ''}")
    lines.append("]")
    return lines


def model_toml(model) -> str:
    """The model file of ``model`` (parameter values as ``model.value`` gives them, overrides applied).

    ``load_model_text(model_toml(m))`` equals ``m`` in name, description, parameters, bodies, connections and
    sources; the text differs from the file ``m`` was read from (comments and the layout are not kept)."""
    lines = _table("[model]", {"name": model.name, "description": model.description or None})
    if model.parameters:
        lines += ["", "[parameters]"]
        lines += [f"{_key(n)} = {_value(_parameter(p))}" for n, p in model.parameters.items()]
    for b in model.bodies:
        lines += [""] + _table("[[bodies]]", _body(b))
    for c in model.connections:
        lines += [""] + _table(
            "[[connections]]",
            {"name": c.name, "a": _attachment(c.a), "b": _attachment(c.b),
             "stiffness": _ref(c.stiffness), "damping": _ref(c.damping)},
        )  # fmt: skip
    for s in model.sources:
        lines += [""] + sources_toml(s)
    return "\n".join(lines) + "\n"
