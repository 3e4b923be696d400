"""toolkit.model_file: the model file writer and reader round-trip (write -> read gives the same model)."""

import dataclasses

import numpy as np
import pytest

from toolkit.model import PAPER_MODEL_PATH, SineTerm, Source, load_model, load_model_text
from toolkit.model_file import model_toml

FIELDS = ("name", "description", "bodies", "connections", "sources")


def _same(a, b) -> None:
    for f in FIELDS:
        assert getattr(a, f) == getattr(b, f), f
    assert dict(a.parameters) == dict(b.parameters)
    np.testing.assert_array_equal(a.matrices().K, b.matrices().K)
    np.testing.assert_array_equal(a.matrices().C, b.matrices().C)


def test_the_paper_model_reads_back_equal():
    model = load_model(PAPER_MODEL_PATH)
    text = model_toml(model)
    back = load_model_text(text, source="written.toml")
    _same(model, back)
    assert model_toml(back) == text  # the writer is a fixed point once read back
    assert back.tunable.keys() == model.tunable.keys() == {"k4", "c4", "k6", "c6"}


def test_a_changed_model_reads_back_with_its_changes():
    """New parameter values (overrides), a log-scaled range, an escaped description, an offset source."""
    model = load_model(PAPER_MODEL_PATH).with_params({"k4": 3949.0, "c6": 1234.5})
    params = dict(model.parameters)
    params["k6"] = dataclasses.replace(
        params["k6"],
        description='chain "lift" \\ line\nsecond',
        range=dataclasses.replace(params["k6"].range, scale="log"),
    )
    extra = Source(name="F9 fit", body=model.bodies[0].name, longitudinal_m=1.25, lateral_m=-0.4,
                   phase_reference_s=12.5, terms=(SineTerm(amplitude=3.0, frequency_hz=7.25, phase_rad=-1.0),))  # fmt: skip
    changed = dataclasses.replace(model, parameters=params, sources=model.sources + (extra,))
    back = load_model_text(model_toml(changed))
    _same(changed, back)
    assert back.parameters["k4"].value == 3949.0 and back.parameters["c6"].value == 1234.5
    assert back.parameters["k6"].scale == "log" and back.parameters["k6"].description.endswith("\nsecond")
    assert back.sources[-1] == extra
    t = np.linspace(12.0, 13.0, 11)
    np.testing.assert_allclose(back.sources[-1].force(t), 3.0 * np.sin(2 * np.pi * 7.25 * (t - 12.5) - 1.0))


def test_a_value_the_file_cannot_hold_is_refused():
    model = load_model(PAPER_MODEL_PATH)
    bad = dataclasses.replace(
        model, description=None, bodies=(dataclasses.replace(model.bodies[0], mass_kg=float("nan")),)
    )
    with pytest.raises(ValueError, match="finite"):
        model_toml(bad)
