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
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import numpy as np

import sample_data
from harvib.base.errors import HarvibError
from toolkit.model_file import (  # the model file's tables (imported from here by callers too)
    _UNIT_KIND,
    GROUND_TRACKS,
    MAX_MODEL_BYTES,
    PHYSICAL_RANGE,
    Attachment,
    Body,
    Connection,
    ModelContents,
    ModelFileError,
    Parameter,
    SineTerm,
    Source,
    parse_model_text,
    physical_problem,
    read_model_file,
)
from toolkit.ranges import range_problem

__all__ = ["GROUND_TRACKS", "MAX_MODEL_BYTES", "PAPER_DOF_ORDER", "PAPER_MODEL_PATH", "PHYSICAL_RANGE",
           "Attachment", "Body", "Connection", "Matrices", "Model", "ModelFileError", "Parameter", "SineTerm",
           "Source", "check_conditioning", "load_model", "load_model_text", "parse_point", "physical_problem"]  # fmt: skip

PAPER_MODEL_PATH = sample_data.PAPER_MODEL  # the paper's model, shipped as package data

# The paper's DOF order (docs/cli.md, JSON keys).
PAPER_DOF_ORDER = ("x1", "alpha", "beta", "x2", "gamma", "delta", "x3", "x4", "x5", "x6", "x7", "x8")

MAX_FREQUENCY_HZ = 1e5  # a mode above this is a numerically stiff, ill-conditioned system, not a machine
MAX_MASS_CONDITION = 1e12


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
class Model(ModelContents):
    """A validated machine model: a model file's contents (``toolkit.model_file.ModelContents``: name,
    description, bodies, connections, sources, parameters, text, source_path), checked to make a well-posed
    system, with any parameter overrides. Build with :func:`load_model` / :func:`load_model_text`."""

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


def load_model(path: str | Path) -> Model:
    """Read and validate a model file (``toolkit.model_file.read_model_file``, then ``check_conditioning``);
    errors (``ModelFileError``) name the file and the key."""
    return _checked(read_model_file(path))


def load_model_text(text: str, source: str = "<model text>") -> Model:
    """``load_model`` of a model file's text; ``source`` names it in errors."""
    return _checked(parse_model_text(text, source))


def _checked(contents: ModelContents) -> Model:
    model = Model(**{f.name: getattr(contents, f.name) for f in fields(contents)})
    check_conditioning(model)
    return model
