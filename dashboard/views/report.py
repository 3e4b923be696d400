"""Report page: build the PDF validation report for the current selection and download it."""

from __future__ import annotations

import tempfile
from pathlib import Path

import streamlit as st

import reports
from dashboard import cache, state
from dashboard.session import session

TITLE = "Report"
REPORT_KEY = "report_pdf"
NONE = "none"
CURRENT_SIM = "the simulation on the Model page"
CURRENT_OPT = "the run on the Optimisation page"


def _run_choice(label: str, store: str, kind: str, current_label: str, current, key: str):
    options = [NONE]
    if current is not None:
        options.append(current_label)
    options += [f"stored: {n}" for n in cache.list_runs(store, kind)]
    default = 1 if len(options) > 1 else 0
    return st.selectbox(label, options, index=default, key=key)


def _resolve(choice: str, store: str, current) -> tuple[str | None, str | None, object | None]:
    """(path, name, in-memory run) to put in the report: a stored run by path and name, or the current one as it
    is (``reports.build_report`` takes the toolkit's result objects; nothing is written to a file)."""
    if choice == NONE:
        return None, None, None
    if choice.startswith("stored: "):
        return store, choice[len("stored: ") :], None
    return None, None, current


def render() -> None:
    st.title(TITLE)
    picked = state.select_store_recording_channel(label="Channel to validate")
    if picked is None:
        return
    store, name, rec, channel = picked
    sim_current = session.simulation
    opt_current = session.optimisation
    c1, c2 = st.columns(2)
    with c1:
        sim_choice = _run_choice("Simulation", store, "simulations", CURRENT_SIM, sim_current, "report_sim")
    with c2:
        opt_choice = _run_choice(
            "Optimisation run", store, "optimizations", CURRENT_OPT, opt_current, "report_opt"
        )
    d1, d2 = st.columns(2)
    dof = d1.text_input(
        "Simulated quantity (DOF like x1, or BODY:LONGITUDINAL_M:LATERAL_M; empty: the "
        "recording's measurement point)",
        value=session.simulated_dof,
        key="report_dof",
    )
    tolerance = d2.number_input(
        "RMS-error limit (%) of the verdict",
        min_value=0.1,
        value=float(session.tolerance_pct),
        key="report_tolerance",
    )
    if st.button("Build PDF report", type="primary", key="report_build"):
        bar = st.progress(0.0, text="Collecting the inputs…")
        with state.shown_errors("report"), tempfile.TemporaryDirectory(prefix="harvib-report-") as tmp_dir:
            sim_path, sim_name, sim_run = _resolve(sim_choice, store, sim_current)
            bo_path, bo_name, bo_run = _resolve(opt_choice, store, opt_current)
            bar.progress(0.3, text="Laying out the report (statistics, spectra, fits, figures)…")
            out = Path(tmp_dir) / f"harvib_report_{name}_{channel}.pdf"  # the PDF is kept in the session
            summary = reports.build_report(
                store,
                name,
                out_path=out,
                sim_path=sim_path,
                sim_name=sim_name,
                bo_path=bo_path,
                bo_name=bo_name,
                channel=channel,
                dof=dof or None,
                tolerance_percent=float(tolerance),
                simulation=sim_run,
                optimization=bo_run,
            )
            st.session_state[REPORT_KEY] = (out.name, out.read_bytes(), summary.to_dict())
            bar.progress(1.0, text=f"Report ready: {summary.pages} pages")
    done = st.session_state.get(REPORT_KEY)
    if not done:
        st.info("Choose what goes in the report, then press Build PDF report.")
        return
    fname, data, summary = done
    m1, m2, m3 = st.columns(3)
    m1.metric("Pages", summary["pages"])
    m2.metric("Verdict", summary["verdict"] or "no simulation")
    err = summary.get("rms_error_percent")
    m3.metric("RMS error", f"{err:.2f} %" if err is not None else "—")
    st.download_button(
        "Download the PDF report",
        data,
        file_name=fname,
        mime="application/pdf",
        type="primary",
        key="report_download",
    )
    st.markdown("**Sections**  \n" + "  \n".join(summary["sections"]))
    with st.expander(f"{len(summary['figures'])} figures, {len(summary['tables'])} tables"):
        st.markdown("\n".join(f"- {c}" for c in [*summary["figures"], *summary["tables"]]))
