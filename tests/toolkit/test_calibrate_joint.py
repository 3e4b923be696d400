"""Joint calibration on issue 23's synthetic two-sensor test (one seed; 20 in benchmarks/coverage_joint.py):
the paper's model with k4 x 1.8 recorded at the front frame and on the soil-cutting disc."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from model_files import as_scalar_spectrum, channel_subset, two_sensor_runs  # noqa: E402

from toolkit import calibrate  # noqa: E402
from toolkit.calibrate_joint import calibrate_joint  # noqa: E402
from toolkit.model import PAPER_MODEL_PATH, load_model  # noqa: E402

FS = 100.0
BAND = (0.5, 20.0)


@pytest.fixture(scope="module")
def case():
    nominal = load_model(PAPER_MODEL_PATH)
    truth = nominal.with_params({"k4": 1.8 * nominal.parameters["k4"].value})
    runs = two_sensor_runs(4, truth, n_runs=2, duration_s=60.0, fs=FS, band=BAND)
    return nominal, truth, runs, [calibrate.parse_range("k4=1000:8000:log")]


@pytest.fixture(scope="module")
def joint(case):
    nominal, _, runs, ranges = case
    return calibrate_joint(nominal, runs, ranges, seed=1)


def test_two_sensors_recover_k4_the_frame_alone_cannot(case, joint):
    nominal, truth, runs, ranges = case
    k4 = truth.parameters["k4"].value
    e = joint.estimates[0]
    assert e.identifiable and e.ci95[0] <= k4 <= e.ci95[1] and e.ci95[1] - e.ci95[0] < 0.05 * k4
    assert abs(joint.updated.parameters["k4"].value - k4) < 0.03 * k4
    # the fitted noise floor is the 0.05 m/s^2 of the synthetic sensors, on both channels
    assert all(0.035 < v < 0.065 for v in joint.noise_rms_m_s2.values())
    frame = calibrate.calibrate(nominal, [as_scalar_spectrum(r, 0) for r in runs], ranges, seed=1)
    assert not frame.estimates[0].identifiable
    js = joint.to_json(curves=True)
    assert (
        js["joint"] and set(js["parameters"]) == {"k4"} and len(js["after"]) == 4 and len(js["curves"]) == 4
    )
    assert set(js["curves"]) == set(js["after"]) == {"run0/ch0", "run0/ch1", "run1/ch0", "run1/ch1"}


def test_frame_channel_alone_by_the_joint_code_is_wide(case, joint):
    nominal, _, runs, ranges = case
    res = calibrate_joint(nominal, channel_subset(runs, [0]), ranges, seed=1, popsize=5, maxiter=8)
    assert res.estimates[0].std_unit > 10 * joint.estimates[0].std_unit
    # the same rule as toolkit.calibrate's (toolkit.identifiability): the frame alone does not pin k4
    assert not res.estimates[0].identifiable and not res.estimates[0].applied and res.estimates[0].reason
    assert res.updated.parameters["k4"].value == nominal.parameters["k4"].value


def test_each_channel_gets_the_verdict_compare_gives_it_at_its_point(case, joint):
    """``with_verdicts`` on a joint result: every channel of every run judged before and after by
    ``toolkit.run_check.check_run`` at its own point (the rule ``compare`` applies per channel), the runs'
    seeds those of the single-channel path (calibration seed + recording index); the JSON carries them."""

    from model_files import TWO_SENSOR_POINTS

    from toolkit.calibrate_check import with_verdicts
    from toolkit.excitation import RoadExcitation
    from toolkit.model import parse_point
    from toolkit.run_check import check_run
    from toolkit.simulate import simulate

    nominal, truth, runs, _ = case
    series = {}
    for k, run in enumerate(runs):  # records of the truth at each channel's point (their own road)
        sim = simulate(
            truth, RoadExcitation(road_class="D", speed_m_s=0.58), duration_s=60.0, fs=FS, seed=90 + k
        )
        for ch, p in zip(run.channels, TWO_SENSOR_POINTS, strict=True):
            series[f"{run.name}/{ch}"] = (sim.point_acceleration(*parse_point(p)), FS)
    checked = with_verdicts(joint, series)
    assert [f.key for f in checked.before] == [f.key for f in joint.before] == list(series)
    seed = int(joint.settings.get("seed", 0))
    for k, (b, a) in enumerate(zip(checked.before, checked.after, strict=True)):
        x, fs = series[b.key]
        kw = {"point": parse_point(b.point), "speed_m_s": 0.58, "seed": seed + k // 2, "label": b.key}
        for fit, model in ((b, nominal), (a, joint.updated)):
            want = check_run(model, x, fs, **kw)
            assert fit.check.seed == want.seed and fit.verdict == want.verdict in ("pass", "fail")
            assert fit.check.rms_error_percent == want.rms_error_percent
            assert fit.check.validation.failed == want.validation.failed
    assert [f.verdict for f in joint.before] == ["not checked"] * 4  # the result itself is unchanged
    js = checked.to_json()
    for fits in (js["before"], js["after"]):
        assert all(f["verdict"] in ("pass", "fail") and "criteria" in f["validation"] for f in fits.values())
        assert list(next(iter(fits.values())))[:2] == ["verdict", "run"]
    assert {f["validation"]["seed"] for f in js["after"].values()} == {seed, seed + 1}
    # the records come from the truth: the updated model (k4 within 3 % of it) passes on every channel
    assert {f["verdict"] for f in js["after"].values()} == {"pass"}, js["after"]
