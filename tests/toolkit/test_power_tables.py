"""The JSON of what a test could see: ``PowerTable`` (one verdict) and ``CampaignPower`` (a day's pooled test)
share ``toolkit.power.DetectableFactors``; their ``power`` and ``power_context`` keys, exactly."""

import pytest

from toolkit.campaign_power import CampaignPower
from toolkit.excitation import RoadExcitation
from toolkit.power import ROAD_LEVEL, Detectable, DetectableFactors, PowerSetting, PowerTable
from toolkit.validation import ValidationSpec

FACTORS = {
    "ka1": Detectable(decrease=0.64, increase=1.3),
    "k4": Detectable(decrease=None, increase=None),
    "c6": Detectable(decrease=None, increase=4.0),
    ROAD_LEVEL: Detectable(decrease=None, increase=None),
}
POWER_JSON = {
    "ka1": {"decrease": 0.64, "increase": 1.3},
    "k4": {"decrease": None, "increase": None},
    "c6": {"decrease": None, "increase": 4.0},
    ROAD_LEVEL: {"decrease": None, "increase": None},
}


@pytest.fixture
def table():
    road = RoadExcitation(speed_m_s=0.58, gq_n0_m3=1e-5)
    setting = PowerSetting(point="frame:3.5:0", excitation=road, fs=1000.0, duration_s=30.0, road_fitted=True)
    return PowerTable(parameters=FACTORS, false_fail_probability=0.02, setting=setting, spec=ValidationSpec(),
                      notes=("road level fitted to the run: not detectable by construction",))  # fmt: skip


@pytest.fixture
def campaign():
    return CampaignPower(parameters=FACTORS, alpha=0.01, n_runs=3, dof=42)


def test_both_are_detectable_factors_with_the_same_power_json(table, campaign):
    assert isinstance(table, DetectableFactors) and isinstance(campaign, DetectableFactors)
    assert table.to_dict() == campaign.to_dict() == POWER_JSON
    assert list(table.to_dict()) == list(FACTORS)  # in the parameters' order


def test_a_verdict_lists_the_fitted_road_level_as_unseen_the_pooled_test_does_not(table, campaign):
    assert table.not_seen == ("k4", ROAD_LEVEL)
    assert campaign.not_seen == ("k4",)  # fitted to each run: never listed (CampaignPower.UNLISTED)
    assert "in: k4, road_level." in table.words() and "in: k4 (the road level" in campaign.words()


def test_the_power_context_keys_and_values(table, campaign):
    assert table.context() == {
        "detection_probability": 0.8, "factor_range": [0.1, 10.0], "false_fail_probability": 0.02,
        "point": "frame:3.5:0", "speed_m_s": 0.58, "gq_n0_m3": 1e-5, "tracks": "same", "fs": 1000.0,
        "duration_s": 30.0, "road_fitted": True, "not_detectable": ["k4", ROAD_LEVEL],
        "method": "toolkit.power (exact model PSD, Welch estimate distribution; no Monte Carlo)",
        "notes": ["road level fitted to the run: not detectable by construction"],
    }  # fmt: skip
    assert campaign.context() == {
        "detection_probability": 0.8, "factor_range": [0.1, 10.0], "false_fail_probability": 0.01,
        "n_runs": 3, "dof": 42, "not_detectable": ["k4"],
        "method": "toolkit.campaign_power (noncentral chi^2 of the pooled test; no Monte Carlo)", "notes": [],
    }  # fmt: skip
    assert list(campaign.context())[:3] == ["detection_probability", "factor_range", "false_fail_probability"]


def test_every_factor_seen_says_so(campaign):
    seen = CampaignPower(parameters={"ka1": FACTORS["ka1"], ROAD_LEVEL: FACTORS[ROAD_LEVEL]}, alpha=0.01,
                         n_runs=3, dof=42)  # fmt: skip
    assert seen.not_seen == () and "in every parameter" in seen.words()
