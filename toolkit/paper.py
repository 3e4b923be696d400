"""The reference paper's published results next to ours (Meng et al. 2025, section 3.2), stated honestly.

One place for the reproduction table, what the paper's own numbers imply, every miss above 5 %,
and the assumptions we made (used by the tests, ``harvib reproduce``, ``harvib demo`` and
docs/paper_reproduction.md, which explains each note).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from toolkit.defaults import OBJECTIVE_WEIGHTS, ROAD_CLASS, SPEED_M_S
from toolkit.excitation import PulseExcitation, RoadExcitation
from toolkit.model import Model
from toolkit.simulate import simulate
from toolkit.stationary import expected_rms, sine_acceleration_mean_square

PAPER_OPTIMUM = {"k4": 3949.0, "c4": 1997.0, "k6": 29395.0, "c6": 3495.0}

# Section 3.2: RMS acceleration (m/s^2) of frame x1, soil-cutting disc x4, lifting chain x6.
PAPER_RMS = {
    ("pulse", "before"): {"x1": 146.92, "x4": 8.88, "x6": 19.48},
    ("pulse", "after"): {"x1": 143.86, "x4": 30.19, "x6": 38.16},
    ("road D", "before"): {"x1": 3.29, "x4": 0.16, "x6": 0.44},
    ("road D", "after"): {"x1": 2.98, "x4": 1.01, "x6": 0.89},
}
# Section 3.2: the objective's value at the pulse optimum, and the disc's printed change.
PAPER_PULSE_OPTIMUM_OBJECTIVE = 44.39
PAPER_DISC_CHANGE_PERCENT = 239.98

# The paper gives no sensor position; 3.5 m ahead of the frame's centre of mass is our assumption.
ASSUMED_SENSOR = ("frame", 3.5, 0.0)
ROAD = {"road_class": ROAD_CLASS, "speed_m_s": SPEED_M_S}  # the paper's field (toolkit/defaults.py)
MISS_THRESHOLD_PERCENT = 5.0

OBJECTIVE_SIGN_NOTE = (
    "Objective sign: the paper prints J = 0.46 x1 - 0.16 x4 + 0.38 x6. harvib minimises 0.46 x1 - 0.16 x4 - 0.38 x6. "
    "This is a choice: the paper's stated goal (less frame vibration, more disc and chain vibration for soil and "
    "potato separation) and its reported optimum both need the minus; the literal '+' form is minimised at "
    "k6 = 15000, c6 = 1000 (the lower corner of the chain's range), far from the reported optimum."
)
SENSOR_NOTE = (
    "Sensor point: the paper gives no accelerometer position. 3.5 m ahead of the frame's centre of mass on its "
    "centre line is harvib's assumption (front of the frame), and even its sign is ambiguous: the lifting "
    "device's front and rear mounts sit at +2.14 m and +3.04 m."
)
FS_NOTE = (
    "Sample rate: under the pulse the frame's RMS is dominated by c q'/m at the two pulse edges, so it depends on "
    "how q' is sampled (here the slope of the first-order hold, 1 m in one sample). The disc and the chain do "
    "not depend on it."
)
ROAD_200HZ_NOTE = (
    "The 200 Hz column is an assumption fitted after the fact: the paper does not state the band of its "
    "white-noise road, and records sampled at 200 Hz happen to bring the frame close to its 3.29 m/s^2. "
    "The main column is 1 kHz, the paper's measurement rate."
)
FORCE_UNITS_NOTE = (
    "Internal sources: the paper's F5-F8 are its measured accelerations taken as forces in newtons (F5: 4.89 N "
    "at 15.362 Hz on an 892 kg storage bin). harvib reproduces that convention, so the 'multi-source' excitation "
    "does almost nothing next to the road."
)


def objective(rms) -> float:
    """J = sum of OBJECTIVE_WEIGHTS[d] * rms[d] (eq. 19 with harvib's sign choice), m/s^2."""
    return float(sum(w * float(rms[d]) for d, w in OBJECTIVE_WEIGHTS.items()))


def implied_by_objective() -> dict[str, float]:
    """What the paper's J = 44.39 implies for each DOF when the other two keep their printed values,
    and the J its printed x1, x4, x6 give (46.84). The paper's printed change of the disc,
    +239.98 %, agrees with its printed x4 = 30.19 (8.88 -> 30.19), so J and x4 cannot both hold."""
    after = PAPER_RMS[("pulse", "after")]
    J = PAPER_PULSE_OPTIMUM_OBJECTIVE
    out = {"objective_printed": J, "objective_at_printed_rms": objective(after)}
    for dof, w in OBJECTIVE_WEIGHTS.items():
        rest = sum(wd * after[d] for d, wd in OBJECTIVE_WEIGHTS.items() if d != dof)
        out[f"{dof}_from_objective"] = (J - rest) / w
    before = PAPER_RMS[("pulse", "before")]["x4"]
    out["x4_change_percent_from_printed"] = 100.0 * (after["x4"] - before) / before
    out["x4_change_percent_printed"] = PAPER_DISC_CHANGE_PERCENT
    return out


def paper_implied_disc_rms_after() -> float:
    """The disc RMS (m/s^2) that the paper's J = 44.39 implies beside its printed x1 and x6: 45.53."""
    return implied_by_objective()["x4_from_objective"]


def reproduction_table(
    model: Model, *, fs: float = 1000.0, road_fs_alt: float | None = 200.0
) -> pd.DataFrame:
    """Paper vs harvib RMS for pulse (10 s simulation) and class-D road at 0.58 m/s (exact RMS).

    Rows: (excitation, parameters, DOF); columns: paper, harvib, difference_percent, and the road
    RMS for records sampled at ``road_fs_alt`` (the frame's RMS depends on the sample rate).
    Internal sources as toolkit.defaults says (on); they change nothing visible (FORCE_UNITS_NOTE).
    """
    rows = []
    for label, params in (("before", {}), ("after", PAPER_OPTIMUM)):
        m = model.with_params(params)
        pulse = simulate(m, PulseExcitation(), duration_s=10.0, fs=fs).rms_acceleration
        road = expected_rms(m, RoadExcitation(**ROAD), fs=fs)
        alt = expected_rms(m, RoadExcitation(**ROAD), fs=road_fs_alt) if road_fs_alt else None
        for exc, values in (("pulse", pulse), ("road D", road)):
            for dof in ("x1", "x4", "x6"):
                paper = PAPER_RMS[(exc, label)][dof]
                row = {"excitation": exc, "parameters": label, "dof": dof, "paper": paper,
                       "harvib": float(values[dof]),
                       "difference_percent": 100.0 * (float(values[dof]) - paper) / paper}  # fmt: skip
                if alt is not None:
                    row[f"harvib_at_{road_fs_alt:g}_hz"] = (
                        float(alt[dof]) if exc == "road D" else float("nan")
                    )
                rows.append(row)
    return pd.DataFrame(rows).set_index(["excitation", "parameters", "dof"])


def misses(table: pd.DataFrame, threshold_percent: float = MISS_THRESHOLD_PERCENT) -> list[dict]:
    """Every row of the reproduction table that differs from the paper by more than ``threshold_percent``."""
    out = []
    for (exc, params, dof), r in table.iterrows():
        if abs(r["difference_percent"]) > threshold_percent:
            out.append({"excitation": exc, "parameters": params, "dof": dof, "paper": float(r["paper"]),
                        "harvib": float(r["harvib"]), "difference_percent": float(r["difference_percent"])})  # fmt: skip
    return out


def sensor_point_rms(model: Model, *, fs: float = 1000.0, longitudinal_m: float = ASSUMED_SENSOR[1]) -> dict:
    """Exact road RMS (class D, 0.58 m/s) at the assumed sensor point and at its mirror image (m/s^2)."""
    body, _, lat = ASSUMED_SENSOR
    pts = {"plus": (body, abs(longitudinal_m), lat), "minus": (body, -abs(longitudinal_m), lat)}
    r = expected_rms(model, RoadExcitation(**ROAD), fs=fs, points=pts)
    return {"longitudinal_m": abs(longitudinal_m), "fs": fs, "rms_at_plus": float(r["plus"]),
            "rms_at_minus": float(r["minus"]), "frame_centre_of_mass_rms": float(r["x1"])}  # fmt: skip


def pulse_frame_rms_by_fs(model: Model, rates=(250.0, 500.0, 1000.0, 2000.0, 4000.0)) -> dict[float, dict]:
    """Pulse RMS of x1, x4, x6 (m/s^2, 10 s) for each sample rate: only the frame moves with fs."""
    out = {}
    for fs in rates:
        r = simulate(model, PulseExcitation(), duration_s=10.0, fs=fs).rms_acceleration
        out[float(fs)] = {d: float(r[d]) for d in ("x1", "x4", "x6")}
    return out


def pulse_frame_rms_central_difference(model: Model, *, fs: float = 1000.0) -> dict[str, float]:
    """Pulse RMS (m/s^2, 10 s) with q' taken as the central difference of the sampled pulse
    (numpy.gradient) and fed as an input, instead of the slope of the first-order hold."""
    from harvib.base.numeric import rms
    from toolkit import lti

    mats = model.matrices()
    h = 1.0 / fs
    q = PulseExcitation().sample(int(round(10.0 * fs)), fs)
    qdot = np.gradient(q, h, axis=0)
    u = np.hstack([q, np.zeros((q.shape[0], mats.B_f.shape[1])), qdot])
    B0 = np.hstack([mats.B_k, mats.B_f, mats.B_c])
    _, _, a = lti.solve(mats.M, mats.C, mats.K, B0, np.zeros_like(B0), u, h)
    return {d: float(rms(a[:, i])) for i, d in enumerate(mats.dofs) if d in ("x1", "x4", "x6")}


def internal_sources_rms(model: Model) -> dict[str, float]:
    """Steady-state RMS (m/s^2) that the internal sources alone give each DOF (sine response, exact)."""
    ms = sine_acceleration_mean_square(model)
    return {d: float(np.sqrt(v)) for d, v in zip(model.matrices().dofs, ms, strict=True)}


def internal_sources_note(model: Model) -> str | None:
    """The warning ``harvib modes``/``simulate`` print for a model with internal sources: their unit
    and how little they add (None without sources)."""
    if not model.sources:
        return None
    rms = internal_sources_rms(model)
    dof = model.matrices().dofs[0]
    return (
        f"internal sources {', '.join(s.name for s in model.sources)} act as forces in N, amplitudes as written in "
        f"{model.source_path or 'the model file'} (the paper's F5-F8 are its measured accelerations taken as "
        f"newtons); in steady state they add {rms[dof]:.2g} m/s^2 RMS at {dof} (docs/paper_reproduction.md)"
    )


def flexible_mode_counts(model: Model, split_hz: float = 50.0) -> dict:
    """Flexible modes below and above ``split_hz`` (the paper model: 9 from 0.708 to 6.07 Hz plus 2
    stiff lifting-device mount modes at 93 and 185 Hz) and the rigid-body modes."""
    from toolkit.modes import modal_analysis

    ma = modal_analysis(model)
    f = ma.modes["frequency_hz"].to_numpy()
    low, high = f[f < split_hz], f[f >= split_hz]
    return {"below_split": int(low.size), "above_split": int(high.size), "split_hz": split_hz,
            "low_range_hz": [float(low.min()), float(low.max())] if low.size else [],
            "high_hz": [float(v) for v in high], "rigid_body": len(ma.rigid_body_modes)}  # fmt: skip


def reproduction_report(model: Model, *, fs: float = 1000.0) -> dict:
    """Everything ``harvib reproduce --json`` prints: the table, what the paper's J implies, every miss
    above 5 %, the assumptions with their numbers, and the notes (SI units)."""
    table = reproduction_table(model, fs=fs)
    implied = implied_by_objective()
    after = table.xs("after", level="parameters").xs("pulse", level="excitation")["harvib"]
    ours_J = objective(after)
    by_fs = pulse_frame_rms_by_fs(model)
    central = pulse_frame_rms_central_difference(model, fs=fs)
    sensor = sensor_point_rms(model, fs=fs)
    sources = internal_sources_rms(model)
    modes = flexible_mode_counts(model)
    frame_by_fs = {f: v["x1"] for f, v in by_fs.items()}
    miss = misses(table)
    notes = [
        (f"Pulse optimum, disc: the paper's J = {implied['objective_printed']:.2f} and its printed x4 = 30.19 cannot both "
         f"hold. Its printed disc change (+{PAPER_DISC_CHANGE_PERCENT:.2f} %) agrees with x4 = 30.19 "
         f"(+{implied['x4_change_percent_from_printed']:.2f} %), and J at the printed x1, x4, x6 is "
         f"{implied['objective_at_printed_rms']:.2f}. J = 44.39 would follow from x4 = {implied['x4_from_objective']:.2f}, "
         f"or equally from x1 = {implied['x1_from_objective']:.1f} (ours {after['x1']:.1f}) or x6 = "
         f"{implied['x6_from_objective']:.1f}. Our model agrees with J (our x4 = {after['x4']:.2f}, our J = {ours_J:.2f}); "
         "this does not show that the paper's x4 is wrong."),
        OBJECTIVE_SIGN_NOTE,
        (f"{SENSOR_NOTE} Expected road RMS (class D, 0.58 m/s, {fs:g} Hz records): {sensor['rms_at_plus']:.2f} m/s^2 at "
         f"+{sensor['longitudinal_m']:g} m, {sensor['rms_at_minus']:.2f} at -{sensor['longitudinal_m']:g} m, "
         f"{sensor['frame_centre_of_mass_rms']:.2f} at the centre of mass."),
        (f"{FS_NOTE} Frame pulse RMS: "
         + ", ".join(f"{v:.1f} at {f:g} Hz" for f, v in frame_by_fs.items())
         + f" m/s^2; {central['x1']:.1f} with q' as a central difference at {fs:g} Hz (paper 146.92). The agreement at "
         "1 kHz is a property of the sampling convention, not a match."),
        "Every miss above 5 %: " + "; ".join(
            f"{m['excitation']} {m['parameters']} {m['dof']} {m['difference_percent']:+.1f} % "
            f"({m['harvib']:.3g} vs {m['paper']:.3g})" for m in miss) + ".",
        ROAD_200HZ_NOTE,
        (f"Modes: {modes['below_split']} flexible modes from {modes['low_range_hz'][0]:.3f} to "
         f"{modes['low_range_hz'][1]:.2f} Hz plus {modes['above_split']} stiff lifting-device mount modes ("
         + ", ".join(f"{f:.1f}" for f in modes["high_hz"]) + f" Hz), and {modes['rigid_body']} rigid-body mode."),
        (f"{FORCE_UNITS_NOTE} They add {sources['x1']:.2g} m/s^2 RMS at the frame (x1), "
         f"{sources['x4']:.2g} at the disc, {sources['x6']:.2g} at the chain."),
    ]  # fmt: skip
    records = table.reset_index().to_dict(orient="records")
    return {
        "fs": fs, "road": ROAD, "optimum": PAPER_OPTIMUM, "table": records,
        "implied": {**implied, "harvib_objective_after": ours_J, "harvib_x4_after": float(after["x4"])},
        "objective_weights": OBJECTIVE_WEIGHTS, "misses_above_5_percent": miss,
        "sensor_point": sensor, "pulse_frame_rms_by_fs": {f"{f:g}": v for f, v in by_fs.items()},
        "pulse_rms_central_difference": central, "internal_sources_rms": sources, "modes": modes,
        "notes": notes,
    }  # fmt: skip
