"""The machine model: its bodies, connections, sources and parameters, and the assembly of M, C, K.

The model file (TOML) is read and written by ``toolkit.model_file`` (``load_model``, ``load_model_text``,
``model_toml``; the first two are importable from here too). A machine is data (docs/model_and_simulation.md,
"Model file"): bodies with heave/pitch/roll DOFs, connections between attachment points (or the ground) with
stiffness and damping, internal sine sources, and named parameters. Matrices are assembled as
K = sum k g g^T and C = sum c g g^T with g the gradient of the connection's deflection, so they are
symmetric by construction.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Mapping

import numpy as np

import sample_data
from harvib.base.errors import HarvibError
from toolkit.ranges import ParameterRange, range_problem

PAPER_MODEL_PATH = sample_data.PAPER_MODEL  # the paper's model, shipped as package data

# The paper's DOF order (docs/cli.md, JSON keys).
PAPER_DOF_ORDER = ("x1", "alpha", "beta", "x2", "gamma", "delta", "x3", "x4", "x5", "x6", "x7", "x8")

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
MAX_FREQUENCY_HZ = 1e5  # a mode above this is a numerically stiff, ill-conditioned system, not a machine
MAX_MASS_CONDITION = 1e12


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
class Matrices:
    """Assembled second-order model M x'' + C x' + K x = B_k q + B_c q' + B_f f.

    ``B_k``/``B_c`` map the ground inputs (columns ``ground_inputs``: left/right track) and
    ``B_f`` the sources (columns ``source_names``).
    """

    dofs: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B_k: np.ndarray
    B_c: np.ndarray
    B_f: np.ndarray
    ground_inputs: tuple[str, ...]
    source_names: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class Model:
    """A validated machine model. Build with :func:`load_model` / :func:`load_model_text`."""

    name: str
    description: str
    bodies: tuple[Body, ...]
    connections: tuple[Connection, ...]
    sources: tuple[Source, ...]
    parameters: Mapping[str, Parameter]
    text: str
    source_path: str
    overrides: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def sha256(self) -> str:
        """Hash of the model file text plus any parameter overrides (identifies a model run)."""
        h = hashlib.sha256(self.text.encode())
        for k in sorted(self.overrides):
            h.update(f"\n{k}={self.overrides[k]!r}".encode())
        return h.hexdigest()

    @property
    def dofs(self) -> tuple[str, ...]:
        names = []
        for b in self.bodies:
            names += [d for d in (b.heave, b.pitch, b.roll) if d]
        if set(names) == set(PAPER_DOF_ORDER):
            return PAPER_DOF_ORDER
        return tuple(names)

    def acceleration_unit(self, dof: str) -> str:
        """m/s² for a heave DOF, rad/s² for a pitch or roll DOF."""
        for b in self.bodies:
            if dof == b.heave:
                return "m/s²"
            if dof in (b.pitch, b.roll):
                return "rad/s²"
        raise HarvibError(f"{self.source_path}: unknown DOF {dof!r}; DOFs: {', '.join(self.dofs)}")

    @property
    def tunable(self) -> dict[str, Parameter]:
        return {k: p for k, p in self.parameters.items() if p.tunable}

    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise HarvibError(
            f"{self.source_path}: no body named {name!r}; bodies: {[b.name for b in self.bodies]}"
        )

    def value(self, ref: str | float) -> float:
        """Resolve a number or a parameter name to its value (overrides applied)."""
        if isinstance(ref, str):
            return float(self.parameters[ref].value)
        return float(ref)

    def with_params(self, values: Mapping[str, float]) -> Model:
        """Return a copy with named parameters replaced (``{"k4": 3949.0}``)."""
        params = dict(self.parameters)
        for name, val in values.items():
            if name not in params:
                raise HarvibError(
                    f"{self.source_path}: unknown parameter {name!r}; known: {', '.join(sorted(params))}"
                )
            val = float(val)
            if not math.isfinite(val) or val < 0:
                raise HarvibError(f"parameter {name}={val}: expected a finite, non-negative value")
            problem = physical_problem(_UNIT_KIND[params[name].unit], val)
            if problem:
                raise HarvibError(f"parameter {name}={val:g}: {problem}")
            params[name] = replace(params[name], value=val)
        merged = dict(self.overrides) | {k: float(v) for k, v in values.items()}
        model = replace(self, parameters=MappingProxyType(params), overrides=MappingProxyType(merged))
        if values:
            check_conditioning(model)
        return model

    # -------------------------------------------------------------------- assembly
    def _dof_index(self) -> dict[str, int]:
        return {d: i for i, d in enumerate(self.dofs)}

    def point_gradient(self, att: Attachment) -> np.ndarray:
        """Gradient of an attachment point's vertical displacement z = heave + l*pitch + t*roll."""
        idx = self._dof_index()
        g = np.zeros(len(idx))
        if att.body is None:
            return g
        body = self.body(att.body)
        g[idx[body.heave]] += 1.0
        if body.pitch:
            g[idx[body.pitch]] += att.longitudinal_m
        if body.roll:
            g[idx[body.roll]] += att.lateral_m
        if att.rotations_relative_to:
            ref = self.body(att.rotations_relative_to)
            if ref.pitch:
                g[idx[ref.pitch]] -= att.longitudinal_m
            if ref.roll:
                g[idx[ref.roll]] -= att.lateral_m
        return g

    def connection_gradient(self, conn: Connection) -> np.ndarray:
        return self.point_gradient(conn.b) - self.point_gradient(conn.a)

    def matrices(self) -> Matrices:
        """Assemble M, C, K and the input matrices (docs/model_and_simulation.md: K = sum k g g^T)."""
        dofs = self.dofs
        idx = self._dof_index()
        n = len(dofs)
        M = np.zeros((n, n))
        for b in self.bodies:
            M[idx[b.heave], idx[b.heave]] = b.mass_kg
            if b.pitch:
                M[idx[b.pitch], idx[b.pitch]] = b.pitch_inertia_kg_m2
            if b.roll:
                M[idx[b.roll], idx[b.roll]] = b.roll_inertia_kg_m2
        K = np.zeros((n, n))
        C = np.zeros((n, n))
        ground = ("left_track", "right_track")
        B_k = np.zeros((n, len(ground)))
        B_c = np.zeros((n, len(ground)))
        for conn in self.connections:
            g = self.connection_gradient(conn)
            k, c = self.value(conn.stiffness), self.value(conn.damping)
            K += k * np.outer(g, g)
            C += c * np.outer(g, g)
            # A ground end at a road track adds -q to the deflection (sign of the end).
            for end, sign in ((conn.a, -1.0), (conn.b, 1.0)):
                if end.ground in ground:
                    j = ground.index(end.ground)
                    # deflection = g.x + sign*q  ->  force on x: -g (k (g.x + sign q) + ...)
                    B_k[:, j] += -sign * k * g
                    B_c[:, j] += -sign * c * g
        B_f = np.zeros((n, len(self.sources)))
        for j, src in enumerate(self.sources):
            B_f[:, j] = self.point_gradient(
                Attachment(body=src.body, longitudinal_m=src.longitudinal_m, lateral_m=src.lateral_m)
            )
        return Matrices(
            dofs=dofs,
            M=M,
            C=C,
            K=K,
            B_k=B_k,
            B_c=B_c,
            B_f=B_f,
            ground_inputs=ground,
            source_names=tuple(s.name for s in self.sources),
        )


# ------------------------------------------------------------------------ loading
def parse_point(text: str, option: str = "--point") -> tuple[str, float, float]:
    """A point on a body written BODY:LONGITUDINAL_M:LATERAL_M (e.g. ``frame:3.5:0``) ->
    (body, longitudinal_m, lateral_m); ``option`` names the flag or field in the error."""
    parts = str(text).strip().split(":")
    try:
        if len(parts) != 3 or not parts[0].strip():
            raise ValueError
        body, lon, lat = parts[0].strip(), float(parts[1]), float(parts[2])
    except ValueError:
        raise HarvibError(
            f"{option} {text!r}: expected BODY:LONGITUDINAL_M:LATERAL_M, e.g. frame:3.5:0"
        ) from None
    for value in (lon, lat):
        problem = range_problem("point_m", value)
        if problem:
            raise HarvibError(f"{option} {text!r}: {value:g}: {problem}")
    return body, lon, lat


def check_conditioning(model: Model) -> None:
    """Refuse a model whose M, K make an unstable or ill-conditioned system (ModelFileError naming the cause)."""
    import numpy.linalg as la

    try:
        mats = model.matrices()
        masses = np.diag(mats.M)
        if not (np.all(np.isfinite(mats.M)) and np.all(np.isfinite(mats.K)) and np.all(np.isfinite(mats.C))):
            raise ModelFileError(model.source_path, "(model)", "M, C or K holds an inf or NaN")
        if masses.min() <= 0 or masses.max() / masses.min() > MAX_MASS_CONDITION:
            raise ModelFileError(
                model.source_path,
                "bodies",
                f"masses and inertias span {masses.min():g} to "
                f"{masses.max():g}: an ill-conditioned mass matrix (ratio above {MAX_MASS_CONDITION:g})",
            )
        scale = 1.0 / np.sqrt(masses)
        lam = la.eigvalsh(mats.K * np.outer(scale, scale))
    except la.LinAlgError as exc:
        raise ModelFileError(
            model.source_path, "(model)", f"the eigenproblem K x = w² M x fails ({exc})"
        ) from None
    if lam.min() < -1e-9 * max(lam.max(), 1.0):
        raise ModelFileError(
            model.source_path, "connections", "K is not positive semi-definite: the system is unstable"
        )
    f_max = math.sqrt(max(lam.max(), 0.0)) / (2 * math.pi)
    if f_max > MAX_FREQUENCY_HZ:
        lightest = min(model.bodies, key=lambda b: b.mass_kg)
        stiffest = max(model.connections, key=lambda c: model.value(c.stiffness))
        raise ModelFileError(
            model.source_path,
            f"connections.{stiffest.name}",
            f"a mode at {f_max:.3g} Hz (above {MAX_FREQUENCY_HZ:g} Hz): stiffness "
            f"{model.value(stiffest.stiffness):g} N/m against the lightest body {lightest.name!r} "
            f"({lightest.mass_kg:g} kg) is an ill-conditioned system",
        )


def __getattr__(name: str):
    """``load_model`` and ``load_model_text`` live in ``toolkit.model_file`` (the reader beside the writer);
    callers import them from here too. Resolved on first use: model_file imports this module's classes."""
    if name in ("load_model", "load_model_text", "MAX_MODEL_BYTES"):
        from toolkit import model_file

        return getattr(model_file, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
