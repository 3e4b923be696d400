"""Source contributions page: the mean square at a model point from the road and each internal source,
per 1/3-octave band, before and after a design change (``toolkit.contributions``)."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from dashboard import figures_comfort, sidebar, state
from dashboard.safety import plain
from dashboard.views.model import excitation_picker

TITLE = "Source contributions"


def overrides(text: str) -> dict[str, float]:
    """``"k4=3949, c4=900"`` -> {"k4": 3949.0, "c4": 900.0}; a malformed pair names itself."""
    from harvib.base.errors import HarvibError

    out = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, _, value = part.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise HarvibError(f"design change {part!r}: expected NAME=NUMBER, e.g. k4=3949") from None
    return out


def render() -> None:
    st.title(TITLE)
    model = sidebar.model()
    if model is None:
        return
    c1, c2, c3 = st.columns(3)
    point_text = c1.text_input("Point (BODY:LONG:LAT)", value="frame:3.5:0", key="contrib_point")
    fs = c2.number_input(
        "Sample rate of the records (Hz)", min_value=10.0, value=1000.0, step=100.0, key="contrib_fs"
    )
    internal = c3.checkbox("Internal sources on", value=True, key="contrib_internal")
    road = excitation_picker("contrib", allow_none=False)
    after_text = st.text_input("Design change (NAME=VALUE, comma-separated; empty = none), e.g. k4=3949",
                               value="", key="contrib_after")  # fmt: skip
    with state.shown_errors("contributions"):
        from harvib.base.errors import HarvibError
        from toolkit.contributions import design_change, source_contributions
        from toolkit.excitation import RoadExcitation
        from toolkit.model import parse_point

        if not isinstance(road, RoadExcitation):
            raise HarvibError("the contributions are defined for the stationary road; pick 'road'")
        point = parse_point(point_text, "point")
        model.body(point[0])
        with st.spinner("Integrating the model's spectra…"):
            if after_text.strip():
                after_model = model.with_params(overrides(after_text))
                before, after, change = design_change(model, after_model, point, road, fs=float(fs),
                                                      internal_sources=internal)  # fmt: skip
                results = {"before": before, f"after {after_text}": after}
            else:
                before, change = (
                    source_contributions(model, point, road, fs=float(fs), internal_sources=internal),
                    None,
                )
                results = {"design": before}
        st.plotly_chart(figures_comfort.contributions_figure(results), width="stretch", key="contrib_fig")
        ms = before.mean_square_m2_s4
        table = pd.DataFrame({"RMS (m/s²)": before.rms_m_s2(), "mean square ((m/s²)²)": ms,
                              "% of total mean square": 100 * ms / before.total_mean_square_m2_s4})  # fmt: skip
        st.subheader(plain(f"Contributions at {before.point} (total RMS {before.total_rms_m_s2:.4g} m/s²)"))
        st.dataframe(table, width="stretch")
        if change is not None:
            st.subheader("Before and after the design change")
            st.dataframe(change, width="stretch")
        st.caption(
            "Exact in the frequency domain: the road PSD of the sampled system at this fs integrated over each "
            "band, the sources' lines as phasors (shares of a shared line by projection on the total), so the "
            "parts add up to the Lyapunov mean square of toolkit.stationary."
        )
