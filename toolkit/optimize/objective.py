"""The objective J = sum_d w_d rms(d) (paper section 3.2) and its evaluation for one parameter set.

:class:`Problem` holds everything an evaluation needs in picklable form, so a process pool or a
Dask worker rebuilds the model once and evaluates batches (:func:`evaluate_batch`).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from harvib.base.numeric import rms
from toolkit.defaults import OBJECTIVE_WEIGHTS
from toolkit.excitation import PulseExcitation, RoadExcitation, excitation_from_dict
from toolkit.model import Model, load_model_text
from toolkit.optimize.errors import OptimizeError
from toolkit.optimize.settings import (
    PULSE_DURATION_S,
    ROAD_DURATION_S,
    SearchSettings,
    search_settings,
)
from toolkit.simulate import simulate
from toolkit.stationary import expected_rms


@dataclass(frozen=True, kw_only=True)
class ObjectiveSpec:
    """J = sum_d w_d rms(d), minimised: a positive weight lowers a DOF's RMS, a negative one raises it."""

    weights: Mapping[str, float] = field(default_factory=lambda: dict(OBJECTIVE_WEIGHTS))

    def __post_init__(self):
        object.__setattr__(self, "weights", SearchSettings(weights=self.weights).weights)  # validated once

    @classmethod
    def parse(cls, text: str) -> ObjectiveSpec:
        """``"x1=0.46,x4=-0.16,x6=-0.38"``."""
        weights = {}
        for part in text.split(","):
            if not part.strip():
                continue
            dof, sep, value = part.partition("=")
            try:
                if not sep or not dof.strip():
                    raise ValueError
                weights[dof.strip()] = float(value)
            except ValueError:
                raise OptimizeError(f"weights {part!r}: expected DOF=NUMBER, e.g. x1=0.46") from None
        return cls(weights=weights)

    def value(self, rms_by_dof: Mapping[str, float]) -> float:
        missing = [d for d in self.weights if d not in rms_by_dof]
        if missing:
            raise OptimizeError(
                f"objective weights name DOFs {missing} the model does not have; "
                f"DOFs: {', '.join(rms_by_dof)}"
            )
        return float(sum(w * float(rms_by_dof[d]) for d, w in self.weights.items()))

    def describe(self) -> str:
        terms = [f"{'-' if w < 0 else '+'} {abs(w):g}·rms({d})" for d, w in self.weights.items()]
        text = " ".join(terms)
        return text[2:] if text.startswith("+ ") else "-" + text[2:]


@dataclass(frozen=True, kw_only=True)
class Evaluation:
    """One objective evaluation: J and the RMS acceleration of every DOF (m/s², rad/s²)."""

    objective: float
    rms: dict[str, float]


def as_excitation(excitation) -> PulseExcitation | RoadExcitation:
    """An excitation object from ``"pulse"``, ``"road"``, an object or its dict."""
    if isinstance(excitation, (PulseExcitation, RoadExcitation)):
        return excitation
    if isinstance(excitation, Mapping):
        return excitation_from_dict(dict(excitation))
    if excitation == "pulse":
        return PulseExcitation()
    if excitation == "road":
        return RoadExcitation()
    raise OptimizeError(f"excitation {excitation!r}: expected pulse or road")


def evaluate(
    model: Model, params: Mapping[str, float], settings: SearchSettings | None = None, **changes
) -> Evaluation:
    """J and per-DOF RMS for ``params``: pulse simulation, exact stationary road RMS, or road simulations.

    ``road_method="simulated"`` pools the records of all ``seeds`` (RMS over their union).
    """
    s = search_settings(settings, changes)
    exc = as_excitation(s.excitation)
    m = model.with_params(dict(params))
    if isinstance(exc, PulseExcitation):
        values = simulate(
            m, exc, duration_s=s.duration_s or PULSE_DURATION_S, fs=s.fs, internal_sources=s.internal_sources
        ).rms_acceleration
    elif s.road_method == "expected":
        values = expected_rms(m, exc, fs=s.fs, internal_sources=s.internal_sources)
    else:
        records = [
            simulate(
                m,
                exc,
                duration_s=s.duration_s or ROAD_DURATION_S,
                fs=s.fs,
                seed=seed,
                internal_sources=s.internal_sources,
            ).acceleration
            for seed in s.seeds
        ]
        values = pd.Series(rms(np.vstack([r.to_numpy() for r in records]), axis=0), index=records[0].columns)
    rms_by_dof = {str(k): float(v) for k, v in values.items()}
    return Evaluation(objective=ObjectiveSpec(weights=s.weights).value(rms_by_dof), rms=rms_by_dof)


@functools.lru_cache(maxsize=8)
def _cached_model(text: str, source: str, overrides: tuple[tuple[str, float], ...]) -> Model:
    return load_model_text(text, source=source).with_params(dict(overrides))


@dataclass(frozen=True)
class Problem:
    """A model (as its file text and overrides) with the settings that define J: picklable, callable."""

    model_text: str
    model_source: str
    overrides: tuple[tuple[str, float], ...]
    settings: SearchSettings

    @classmethod
    def of(cls, model: Model, settings: SearchSettings) -> Problem:
        exc = as_excitation(settings.excitation)
        road_method = settings.road_method if isinstance(exc, RoadExcitation) else "expected"
        return cls(
            model_text=model.text,
            model_source=model.source_path,
            overrides=tuple(sorted((k, float(v)) for k, v in model.overrides.items())),
            settings=settings.with_changes(excitation=exc.to_dict(), road_method=road_method),
        )

    def __call__(self, params: Mapping[str, float]) -> Evaluation:
        return evaluate(
            _cached_model(self.model_text, self.model_source, self.overrides), params, self.settings
        )


def evaluate_batch(
    problem: Problem, points: Sequence[Mapping[str, float]], executor: Executor | None = None
) -> list[Evaluation]:
    """Evaluate independent parameter sets in order, here or on ``executor`` (a process pool, Dask's client)."""
    if executor is None:
        return [problem(p) for p in points]
    return [f.result() for f in [executor.submit(problem, p) for p in points]]


def is_deterministic(settings: SearchSettings) -> bool:
    """True when J has no sampling noise (the pulse, or the exact expected road RMS)."""
    return as_excitation(settings.excitation).kind == "pulse" or settings.road_method == "expected"
