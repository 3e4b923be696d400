"""FRF page: H1/H2 with coherence and confidence between two channels, peaks against a model's modes."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from dashboard import cache, figures_comfort, sidebar, state

TITLE = "FRF between channels"


def render() -> None:
    st.title(TITLE)
    picked = state.select_store_recording()
    if picked is None:
        return
    store, name, rec = picked
    names = list(rec.channel_names)
    c1, c2, c3, c4 = st.columns([1, 2, 1, 1])
    input_ch = c1.selectbox("Input channel", names, key="frf_input")
    others = [n for n in names if n != input_ch]
    outputs = c2.multiselect("Output channel(s)", others, default=others[:1], key="frf_outputs")
    resolution = c3.number_input("Resolution (Hz)", min_value=0.005, value=min(0.25, rec.fs / 40), step=0.05,
                                 format="%.3f", key="frf_resolution")  # fmt: skip
    fmax = c4.number_input("Show up to (Hz)", min_value=0.1, max_value=rec.fs / 2, value=min(rec.fs / 2, 30.0),
                           key="frf_fmax")  # fmt: skip
    if not outputs:
        st.info("Pick at least one output channel.")
        return
    t0, t1 = state.selected_window(store, name, rec.duration_s)
    with state.shown_errors("FRF"):
        from toolkit.transfer import frf_peaks, mains_lines_in

        resps = cache.frfs(
            store, cache.mtime(store), name, input_ch, tuple(outputs), float(resolution), 0.95, t0, t1
        )
        r0 = resps[0]
        st.caption(
            f"{r0.resolution_hz:.4g} Hz bins, {r0.n_segments} Hann segments (50 % overlap), "
            f"{r0.n_independent:.1f} independent averages; the shaded band is the 95 % interval of |H1| alone "
            "(Student t, docs/frf_contributions.md), not Bendat & Piersol's joint gain-and-phase region (9.90)."
        )
        hum_hz = sorted(set(mains_lines_in(resps))
                        | set(cache.hum_lines_hz(store, cache.mtime(store), name, (input_ch, *outputs), t0, t1)))  # fmt: skip
        peaks = {r.output_name: frf_peaks(r, fmax_hz=fmax, mains_hz=hum_hz) for r in resps}
        st.plotly_chart(figures_comfort.frf_figure({r.output_name: r.to_frame() for r in resps}, unit=r0.unit,
                                                   fmax_hz=fmax, peaks=peaks), width="stretch", key="frf_fig")  # fmt: skip
        rows = [{"output": o, "frequency (Hz)": p.frequency_hz, "|H1|": p.magnitude, "coherence": p.coherence,
                 "damping ratio (half-power)": p.damping_ratio} for o, ps in peaks.items() for p in ps]  # fmt: skip
        st.subheader("Peaks of |H1|")
        st.dataframe(pd.DataFrame(rows), width="stretch", hide_index=True)
        if hum_hz:
            st.caption("Mains hum lines left out of the peaks (no resonances; docs/quality.md): "
                       + ", ".join(f"{f:.2f}" for f in hum_hz) + " Hz.")  # fmt: skip

    st.subheader("Modal identification (pLSCF)")
    ident = None
    with state.shown_errors("modal identification"):
        import numpy as np

        from dashboard import figures_modal
        from toolkit import modal_id
        from toolkit.transfer import identify

        ident = identify(resps, fmax_hz=min(fmax, 20.0) if fmax else None, mains_hz=hum_hz)
        summed = np.sqrt(sum(np.abs(r.h1) ** 2 for r in resps))
        st.plotly_chart(figures_modal.stabilisation_figure(ident, r0.freq_hz, summed, unit=r0.unit), width="stretch",
                        key="frf_stabilisation")  # fmt: skip
        st.caption(
            f"Orders 1-{int(ident.diagram['order'].max())} between {ident.fmin_hz:g} and {ident.fmax_hz:g} Hz; "
            + modal_id.selection_rule()
            + (
                f"; mains lines left out: {', '.join(f'{f:g}' for f in ident.excluded_mains_hz)} Hz"
                if ident.excluded_mains_hz
                else ""
            )
            + (
                f"; left out as fits to noise (peak contribution < {modal_id.MIN_SNR:g}× the FRF's random error): "
                + ", ".join(f"{f:.4g} Hz" for f, _, _ in ident.below_noise)
                if ident.below_noise
                else ""
            )
            + "."
        )

    st.subheader("Identified modes against the model's modes")

    model = sidebar.model()
    if model is None:
        return
    default = ";".join("frame:3.5:0" for _ in outputs)
    text = st.text_input("Model point of each output (BODY:LONG:LAT, ';'-separated, in the order above)", value=default,
                         key="frf_points")  # fmt: skip
    with state.shown_errors("mode table"):
        from harvib.base.errors import HarvibError
        from toolkit.labels import labelled
        from toolkit.model import parse_point
        from toolkit.transfer import mode_table

        points = [parse_point(p, "points") for p in text.split(";") if p.strip()]
        if len(points) != len(resps):
            raise HarvibError(f"points: {len(points)} given for {len(resps)} output channel(s)")
        for b, _, _ in points:
            model.body(b)
        if ident is None:
            raise HarvibError("the modal identification above failed; no mode table")
        table = mode_table(resps, model, points, identification=ident)
        st.dataframe(labelled(table, r0.unit), width="stretch")
        st.caption(
            f"Model modes visible at the points: {table.attrs['visible_modes']}; natural frequencies |λ|/2π on "
            "both sides. MAC (identified shape by LSFD against the model's) with two or more points."
        )
