"""``harvib reproduce --json`` against the paper's printed numbers (Meng et al. 2025, §3.2, eq. 19)."""

import json

import pytest

from harvib.cli.main import main

# The paper's section 3.2, typed in again here (not taken from toolkit.paper): (excitation, parameters, DOF) -> RMS.
PRINTED = {
    ("pulse", "before", "x1"): 146.92, ("pulse", "before", "x4"): 8.88, ("pulse", "before", "x6"): 19.48,
    ("road D", "before", "x1"): 3.29, ("road D", "before", "x4"): 0.16, ("road D", "before", "x6"): 0.44,
    ("pulse", "after", "x1"): 143.86, ("pulse", "after", "x4"): 30.19, ("pulse", "after", "x6"): 38.16,
    ("road D", "after", "x1"): 2.98, ("road D", "after", "x4"): 1.01, ("road D", "after", "x6"): 0.89,
}  # fmt: skip


@pytest.fixture(scope="module")
def report():
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["reproduce", "--json"]) == 0
    return json.loads(out.getvalue())


def test_table_holds_the_papers_printed_numbers(report):
    got = {(r["excitation"], r["parameters"], r["dof"]): r for r in report["table"]}
    assert set(got) == set(PRINTED)
    for key, printed in PRINTED.items():
        r = got[key]
        assert r["paper"] == printed, key
        assert r["difference_percent"] == pytest.approx(100 * (r["harvib"] - printed) / printed, rel=1e-12)
    assert report["optimum"] == {"k4": 3949.0, "c4": 1997.0, "k6": 29395.0, "c6": 3495.0}


def test_what_the_papers_objective_implies(report):
    imp = report["implied"]
    # J = 0.46 x1 - 0.16 x4 - 0.38 x6 at the printed 143.86, 30.19, 38.16
    assert imp["objective_at_printed_rms"] == pytest.approx(
        0.46 * 143.86 - 0.16 * 30.19 - 0.38 * 38.16, rel=1e-12
    )
    assert round(imp["objective_at_printed_rms"], 2) == 46.84
    assert round(imp["x4_from_objective"], 2) == 45.53
    assert round(imp["x1_from_objective"], 1) == 138.5
    assert round(imp["x6_from_objective"], 1) == 44.6
    # the printed +239.98 % belongs to the printed x4 = 30.19 (8.88 -> 30.19), not to 45.5
    assert round(imp["x4_change_percent_from_printed"], 2) == imp["x4_change_percent_printed"] == 239.98
    # our model agrees with J: our disc within 5 % of 45.53, our J within 5 % of 44.39
    assert imp["harvib_x4_after"] == pytest.approx(45.53, rel=0.05)
    assert imp["harvib_objective_after"] == pytest.approx(44.39, rel=0.05)
    assert report["objective_weights"] == {"x1": 0.46, "x4": -0.16, "x6": -0.38}


def test_objective_weights_are_eq_19s_with_harvibs_x6_sign():
    from toolkit.defaults import OBJECTIVE_WEIGHTS

    assert dict(OBJECTIVE_WEIGHTS) == {"x1": 0.46, "x4": -0.16, "x6": -0.38}


def test_every_miss_above_5_percent_is_listed(report):
    listed = {
        (m["excitation"], m["parameters"], m["dof"]): m["difference_percent"]
        for m in report["misses_above_5_percent"]
    }
    expected = {
        (r["excitation"], r["parameters"], r["dof"])
        for r in report["table"]
        if abs(r["difference_percent"]) > 5
    }
    assert set(listed) == expected
    assert round(listed[("road D", "before", "x4")], 1) == 20.5
    assert round(listed[("road D", "before", "x1")], 1) == 14.6
    assert len(listed) == 7  # not "the one large difference"
    note = next(n for n in report["notes"] if n.startswith("Every miss above 5 %"))
    assert "road D before x4 +20.5 %" in note and "road D before x1 +14.6 %" in note


def test_assumptions_carry_their_numbers(report):
    s = report["sensor_point"]
    assert round(s["rms_at_plus"], 2) == 4.58 and round(s["rms_at_minus"], 2) == 3.34
    frame = {float(f): v["x1"] for f, v in report["pulse_frame_rms_by_fs"].items()}
    assert round(frame[250.0]) == 127 and round(frame[4000.0]) == 197
    assert sorted(frame.values()) == [frame[f] for f in sorted(frame)]  # grows with fs
    for v in report["pulse_frame_rms_by_fs"].values():  # the disc and the chain do not move with fs
        assert v["x4"] == pytest.approx(9.14, abs=0.01) and v["x6"] == pytest.approx(19.34, abs=0.015)
    assert 126 < report["pulse_rms_central_difference"]["x1"] < 140
    assert report["internal_sources_rms"]["x1"] == pytest.approx(1.6e-4, rel=0.05)
    assert report["modes"]["below_split"] == 9 and report["modes"]["above_split"] == 2
    text = " ".join(report["notes"])
    for phrase in (
        "cannot both hold",
        "Our model agrees with J",
        "This is a choice",
        "harvib's assumption",
        "after the fact",
        "9 flexible modes",
        "forces in newtons",
        "k6 = 15000, c6 = 1000",
    ):
        assert phrase in text, phrase
    assert "lost sign" not in text and "restored" not in text
