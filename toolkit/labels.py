"""Column headers in words with units for the API's snake_case result columns (tables and CSV files).

Results keep their machine names (``lower_hz``, ``measured_rms``); what a person reads says the
quantity and its unit: ``lower edge (Hz)``, ``measured RMS (m/s²)``. ``{u}`` is the signal's unit,
``{pu}`` the PSD unit (``(m/s²)²/Hz``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pandas is imported by whoever has a frame (a statistics command need not load it)
    import pandas as pd

UNKNOWN_UNIT = "unknown"  # the unit column of a channel stored without one (never taken for m/s²)

HEADERS = {
    "frequency_hz": "frequency (Hz)",
    "lower_hz": "lower edge (Hz)",
    "upper_hz": "upper edge (Hz)",
    "exact_centre_hz": "exact centre (Hz)",
    "rms": "RMS ({u})",
    "measured_rms": "measured RMS ({u})",
    "simulated_rms": "simulated RMS ({u})",
    "rms_ratio": "RMS ratio simulated / measured (-)",
    "ratio_db": "RMS ratio (dB)",
    "coherence": "coherence (-)",
    "share_of_measured_power": "share of measured power (-)",
    "amplitude": "amplitude ({u})",
    "psd": "PSD ({pu})",
    "psd_lower": "PSD lower bound ({pu})",
    "psd_upper": "PSD upper bound ({pu})",
    "measured": "measured ({u})",
    "simulated": "simulated ({u})",
    "difference": "difference ({u})",
    "bin": "bin (-)",
    "band": "band",
    "peak": "peak",
    "mean": "mean ({u})",
    "std": "standard deviation ({u})",
    "max": "maximum ({u})",
    "min": "minimum ({u})",
    "median": "median ({u})",
    "peak_to_peak": "peak-to-peak ({u})",
    "crest_factor": "crest factor (-)",
    "kurtosis": "kurtosis, Pearson (-)",
    "skewness": "skewness (-)",
    "n": "samples (-)",
    "unit": "unit",
    "period_s": "period (s)",
    "phase_rad": "phase (rad)",
    "amplitude_se": "amplitude standard error ({u})",
    "frequency_se_hz": "frequency standard error (Hz)",
    "phase_se_rad": "phase standard error (rad)",
    "resolvable": "resolvable",
    "speed_m_s": "speed (m/s)",
    # identified modes against the model's modes (toolkit.transfer.mode_table)
    "measured_frequency_hz": "measured natural frequency (Hz)",
    "measured_damping_ratio": "measured damping ratio (-)",
    "stable_orders": "orders holding the mode (-)",
    "peak_magnitude": "peak |H1| ({u})",
    "model_mode": "model mode",
    "model_frequency_hz": "model natural frequency (Hz)",
    "model_damping_ratio": "model damping ratio (-)",
    "model_dominant_dof": "model dominant DOF",
    "frequency_error_percent": "frequency error (%)",
    "mac": "MAC (-)",
}


def header(column: str, unit: str | None = "") -> str:
    """The words-and-unit header of a result column (the column itself when it has none).

    ``unit=None``: the signal unit is left out (a table whose unit column says it per row).
    """
    text = HEADERS.get(str(column))
    if text is None:
        return str(column)
    if unit is None:
        return text.replace(" ({u})", "").replace(" ({pu})", "")
    u = unit or "-"
    return text.format(u=u, pu=f"({u})²/Hz" if unit else "unit²/Hz")


def labelled(frame: pd.DataFrame, unit: str | None = "", *, index: bool = True) -> pd.DataFrame:
    """A copy of ``frame`` with its columns (and index name) as headers in words with units
    (``unit=None``: without the signal unit, for a table whose unit column gives it per row)."""
    out = frame.rename(columns={c: header(c, unit) for c in frame.columns})
    if index and out.index.name:
        out.index.name = header(out.index.name, unit)
    out.attrs = dict(frame.attrs)
    return out
