"""The reference paper's published results next to ours (Meng et al. 2025, section 3.2).

One place for the reproduction table used by the tests, ``harvib demo`` and the README.
"""

from __future__ import annotations

import pandas as pd

from toolkit.excitation import PulseExcitation, RoadExcitation
from toolkit.model import Model
from toolkit.simulate import simulate
from toolkit.stationary import expected_rms

PAPER_OPTIMUM = {"k4": 3949.0, "c4": 1997.0, "k6": 29395.0, "c6": 3495.0}

# Section 3.2: RMS acceleration (m/s^2) of frame x1, soil-cutting disc x4, lifting chain x6.
PAPER_RMS = {
    ("pulse", "before"): {"x1": 146.92, "x4": 8.88, "x6": 19.48},
    ("pulse", "after"): {"x1": 143.86, "x4": 30.19, "x6": 38.16},
    ("road D", "before"): {"x1": 3.29, "x4": 0.16, "x6": 0.44},
    ("road D", "after"): {"x1": 2.98, "x4": 1.01, "x6": 0.89},
}
# Section 3.2: the objective J = 0.46 x1 - 0.16 x4 - 0.38 x6 (eq. 19) at the pulse optimum.
PAPER_PULSE_OPTIMUM_OBJECTIVE = 44.39


def paper_implied_disc_rms_after() -> float:
    """The disc RMS (m/s²) that the paper's own J = 44.39 implies with its frame and chain RMS after
    optimisation: x4 = (0.46 x1 - 0.38 x6 - J) / 0.16 = 45.5 m/s², not the 30.19 printed beside it
    (30.19 would give J = 46.85). The paper's numbers disagree with each other for the disc."""
    after = PAPER_RMS[("pulse", "after")]
    return (0.46 * after["x1"] - 0.38 * after["x6"] - PAPER_PULSE_OPTIMUM_OBJECTIVE) / 0.16


def reproduction_table(model: Model, *, fs: float = 1000.0, road_fs_alt: float | None = 200.0) -> pd.DataFrame:
    """Paper vs harvib RMS for pulse (10 s simulation) and class-D road at 0.58 m/s (exact RMS).

    Rows: (excitation, parameters, DOF); columns: paper, harvib, difference_percent, and the road
    RMS for records sampled at ``road_fs_alt`` (the frame's RMS depends on the sample rate).
    """
    rows = []
    for label, params in (("before", {}), ("after", PAPER_OPTIMUM)):
        m = model.with_params(params)
        pulse = simulate(m, PulseExcitation(), duration_s=10.0, fs=fs).rms_acceleration
        road = expected_rms(m, RoadExcitation(road_class="D", speed_m_s=0.58), fs=fs)
        alt = expected_rms(m, RoadExcitation(road_class="D", speed_m_s=0.58), fs=road_fs_alt) if road_fs_alt else None
        for exc, values in (("pulse", pulse), ("road D", road)):
            for dof in ("x1", "x4", "x6"):
                paper = PAPER_RMS[(exc, label)][dof]
                row = {"excitation": exc, "parameters": label, "dof": dof, "paper": paper,
                       "harvib": float(values[dof]),
                       "difference_percent": 100.0 * (float(values[dof]) - paper) / paper}
                if alt is not None:
                    row[f"harvib_at_{road_fs_alt:g}_hz"] = float(alt[dof]) if exc == "road D" else float("nan")
                rows.append(row)
    return pd.DataFrame(rows).set_index(["excitation", "parameters", "dof"])
