"""Campaign page: every run of the store side by side (statistics with metadata, PSDs overlaid, a
statistic against a numeric metadata such as the forward speed)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import streamlit as st

from dashboard import cache, figures_campaign, state
from dashboard.safety import plain
from dashboard.session import session
from harvib.base.units import SI_ACCELERATION
from toolkit.labels import header, labelled
from toolkit.run_context import how_to_set
from toolkit.timeseries import Signal

TITLE = "Campaign"
ALL_CHANNELS = "all channels"
FILTER_COLUMNS = ("point", "field", "condition")
STAT_CHOICES = (
    "rms",
    "max",
    "min",
    "mean",
    "median",
    "peak_to_peak",
    "std",
    "crest_factor",
    "kurtosis",
    "skewness",
)
# Samples (every channel of every run) the page reads for its statistics and verdict without being asked:
# campaign_stats read 18 M samples (200 runs of 30 s x 3 at 1 kHz) in 2.3-2.8 s near idle (ingest/store_read.py).
# A larger campaign first shows its runs from the store's listing and reads every sample when asked.
AUTO_SAMPLES = 20_000_000
READ_ALL_KEY = "campaign_read_all"  # the store whose every run the user asked to read
X_LABELS = {"speed_m_s": "forward speed (m/s)", "duration_s": "duration (s)", "fs_hz": "sample rate (Hz)",
            "sensitivity": "sensitivity"}  # fmt: skip


@st.cache_data(show_spinner="Statistics of every run…", max_entries=8)
def _table(store: str, mtime: float, channel: str | None) -> pd.DataFrame:
    from toolkit.campaign import campaign_stats

    return campaign_stats(store, channel=channel)


@st.cache_data(show_spinner=False, max_entries=64)
def _psd(store: str, mtime: float, name: str, channel: str, resolution_hz: float) -> tuple[pd.DataFrame, str]:
    from harvib.base.errors import HarvibError
    from toolkit.spectra import welch_psd

    rec = cache.read_recording(store, name)
    ch = rec.channel(channel)
    try:
        data = Signal.from_channel(ch, fs_hz=rec.fs, where=f"{store}: recording {name!r}").in_si().data
        unit = SI_ACCELERATION
    except HarvibError:
        data, unit = ch.data, ch.unit
    return welch_psd(data, rec.fs, resolution_hz=resolution_hz, unit=unit), unit


@st.cache_data(show_spinner="Campaign verdict over every run…", max_entries=8)
def _campaign_verdict(
    store: str, mtime: float, model_path: str, channel: str
) -> tuple[dict | None, list[str]]:
    """toolkit.campaign_verdict over the runs with a point and a speed (as the day's report): (verdict, notes)."""
    from harvib.base.errors import HarvibError
    from toolkit.campaign_power import with_power
    from toolkit.campaign_verdict import pooled_verdict, run_evidence
    from toolkit.model import load_model

    model = load_model(model_path)
    evidence, notes = [], []
    for row in cache.list_recordings(store):
        name = row["name"]
        md = row.get("metadata") or {}
        if not md.get("point") or not md.get("speed_m_s"):
            notes.append(f"{name}: no point or speed in its metadata")
            continue
        rec = cache.read_recording(store, name)
        try:
            ch = rec.channel(channel)
            data = Signal.from_channel(ch, fs_hz=rec.fs, where=f"{store}: recording {name!r}").in_si().data
            evidence.append(
                run_evidence(
                    model, data, rec.fs, point=md["point"], speed_m_s=float(md["speed_m_s"]), name=name
                )
            )
        except HarvibError as exc:
            notes.append(f"{name}: {exc}")
    if not evidence:
        return None, notes
    verdict = with_power(pooled_verdict(evidence), model)
    return verdict.to_dict() | {"summary": verdict.summary()}, notes


def campaign_samples(rows: list[dict]) -> int:
    """Samples of every channel of every listed run (``harvib list --json`` rows): what reading them costs."""
    return sum(int(r.get("n") or 0) * len(r.get("channels") or ()) for r in rows)


def runs_table(rows: list[dict]) -> pd.DataFrame:
    """One row per run from the store's listing, no sample read: the run, its metadata (the columns
    ``toolkit.campaign.campaign_stats`` gives it), sample rate, duration, start and channels."""
    from types import SimpleNamespace

    from toolkit.campaign import metadata_row

    out = []
    for r in rows:
        md = r.get("metadata") or {}
        meta = SimpleNamespace(**{k: md.get(k) for k in ("point", "speed_m_s", "field", "condition", "notes")},
                               extra=md.get("extra") or {})  # fmt: skip
        fs = float(r["fs"])
        out.append({"recording": r["name"], **metadata_row(meta), "fs_hz": fs, "duration_s": r["n"] / fs,
                    "start_time": r.get("start", ""), "channels": ", ".join(r.get("channels") or ())})  # fmt: skip
    return pd.DataFrame(out)


def reads_every_run(store: str, rows: list[dict]) -> bool:
    """Whether the page computes statistics and verdict of every run now: a small campaign always, a large
    one (over ``AUTO_SAMPLES``) once the user asked for this store."""
    return campaign_samples(rows) <= AUTO_SAMPLES or st.session_state.get(READ_ALL_KEY) == store


def _ask_to_read(store: str, rows: list[dict]) -> None:
    """The note and button of a large campaign whose samples are not read yet."""
    st.info(f"{len(rows)} runs, {campaign_samples(rows) / 1e6:.0f} million samples: the table lists the runs "
            "and their metadata. Their statistics and the campaign verdict read every sample (about a second "
            "per 10 million).")  # fmt: skip
    if st.button("Read every run: statistics and campaign verdict", key="campaign_read_button"):
        st.session_state[READ_ALL_KEY] = store
        st.rerun()


def _verdict_section(store: str, channel: str) -> None:
    """The pooled campaign verdict of a model over every run (the first line of the day's report)."""
    from toolkit.model import PAPER_MODEL_PATH

    st.subheader("Campaign verdict")
    model_path = session.model_path or str(
        PAPER_MODEL_PATH
    )  # the sidebar's model file (a path: cached by it)
    st.caption(
        f"Model file {model_path} (the sidebar's; an uploaded model is not used here): each run is compared "
        "at its own point and speed, with its own road level fitted."
    )
    with state.shown_errors("campaign verdict"):
        verdict, notes = _campaign_verdict(store, cache.mtime(store), model_path, channel)
        if verdict is None:
            st.info("No run has a point and a speed in its metadata: nothing to compare with the model.")
        else:
            (st.success if verdict["pass"] else st.error)(verdict["summary"])
            st.caption(
                "One goodness-of-fit test of the spectral shape over every run in the model's valid band "
                f"{verdict['band_hz'][0]:g}–{verdict['band_hz'][1]:g} Hz, each run with its own fitted road "
                "level (toolkit.campaign_verdict; false-fail rate 0.5 % at p < 0.01, docs/validation.md). "
                "A single run's verdict has little power; this pools them. " + verdict["power_words"]
            )
            rows = [
                {
                    "run": r["name"],
                    "chi^2": f"{r['statistic']:.1f}",
                    "dof": r["dof"],
                    "p": f"{r['p_value']:.2g}",
                    "fitted G_q(n0) (m³)": f"{r['gq_n0_m3_fitted']:.3g}",
                    "worst band": r["worst_band"],
                    "worst z": f"{r['worst_z']:.1f}",
                }
                for r in verdict["runs"]
            ]
            st.dataframe(pd.DataFrame(rows), width="stretch", hide_index=True, key="campaign_verdict_runs")
        for n in notes:
            st.caption(f"not in the test: {n}")


def numeric_columns(table: pd.DataFrame) -> list[str]:
    """Metadata columns that hold numbers in at least two rows (speed first): candidates for the x axis."""
    out = []
    for col in ["speed_m_s", *[c for c in table.columns if c.startswith("extra.")], "duration_s", "fs_hz",
                "sensitivity"]:  # fmt: skip
        if col in table and pd.to_numeric(table[col], errors="coerce").notna().sum() >= 2:
            out.append(col)
    return out


def display_order(table: pd.DataFrame) -> pd.DataFrame:
    """The run, its metadata, then the statistics and the rest (the toolkit's order puts metadata last)."""
    first = [c for c in ("recording", "channel", "point", "speed_m_s", "field", "condition", "unit", "rms", "max",
                         "min", "crest_factor", "kurtosis") if c in table]  # fmt: skip
    return table[first + [c for c in table.columns if c not in first]]


def filter_table(
    table: pd.DataFrame, choices: dict[str, list], speed_range: tuple[float, float] | None
) -> pd.DataFrame:
    """Rows whose metadata is among the chosen values (unset counts as '(not set)') and speed in range."""
    keep = np.ones(len(table), dtype=bool)
    for col, chosen in choices.items():
        keep &= table[col].fillna("").replace("", "(not set)").isin(chosen).to_numpy()
    if speed_range is not None:
        v = pd.to_numeric(table["speed_m_s"], errors="coerce")
        keep &= (v.isna() | v.between(*speed_range)).to_numpy()
    return table[keep]


def _filters(table: pd.DataFrame) -> pd.DataFrame:
    cols = st.columns(len(FILTER_COLUMNS) + 1)
    choices = {}
    for box, col in zip(cols, FILTER_COLUMNS, strict=False):
        values = sorted(set(table[col].fillna("").replace("", "(not set)")))
        choices[col] = box.multiselect(col.capitalize(), values, default=values, key=f"campaign_filter_{col}")
    speeds = pd.to_numeric(table["speed_m_s"], errors="coerce").dropna()
    speed_range = None
    if speeds.nunique() >= 2:
        lo, hi = float(speeds.min()), float(speeds.max())
        speed_range = cols[-1].slider("Forward speed (m/s)", lo, hi, (lo, hi), key="campaign_speed")
    return filter_table(table, choices, speed_range)


def render() -> None:
    st.title(TITLE)
    store = state.open_store()
    if store is None:
        return
    rows = cache.list_recordings(store)  # the page's one store call for its run table
    if not rows:
        st.warning(plain(f"{store}: the store holds no recordings yet; upload exports in the sidebar."))
        return
    read_all = reads_every_run(store, rows)
    c1, c2, c3 = st.columns([1, 1, 2])
    channel = c1.selectbox("Channel", ["Z", "X", "Y", ALL_CHANNELS], key="campaign_channel",
                           help="a channel name or axis; every recording must have it")  # fmt: skip
    with state.shown_errors("campaign statistics"):
        if read_all:
            table = _table(store, cache.mtime(store), None if channel == ALL_CHANNELS else channel)
        else:
            _ask_to_read(store, rows)
            table = runs_table(rows)
        shown = _filters(table)
        sort_by = c2.selectbox("Sort by", list(table.columns), index=list(table.columns).index("recording"),
                               format_func=lambda c: header(c, None), key="campaign_sort")  # fmt: skip
        descending = c3.checkbox("Descending", value=False, key="campaign_descending")
        shown = shown.sort_values(sort_by, ascending=not descending, kind="stable", na_position="last")
        st.caption(f"{shown['recording'].nunique()} of {table['recording'].nunique()} runs, {len(shown)} rows. "
                   + ("" if read_all else "Statistics once every run is read (above). ") +
                   "Statistics over each whole record (toolkit.signals.time_stats, Pearson kurtosis); accelerations "
                   f"in {SI_ACCELERATION}. Click a column header to sort the table too.")  # fmt: skip
        # headers in words; the unit column gives each row's unit (the CSV keeps harvib stats --all --csv's names)
        st.dataframe(
            labelled(display_order(shown), None), width="stretch", hide_index=True, key="campaign_table"
        )
        st.download_button("Download the table (CSV)", shown.to_csv(index=False).encode(),
                           file_name="campaign_stats.csv" if read_all else "campaign_runs.csv",
                           mime="text/csv", key="campaign_csv")  # fmt: skip
        if read_all:
            _verdict_section(store, "Z" if channel == ALL_CHANNELS else channel)
        runs = list(dict.fromkeys(shown["recording"]))
        if not runs:
            st.info("No run matches the filters.")
            return

        st.subheader("Spectra of chosen runs")
        p1, p2, p3 = st.columns([3, 1, 1])
        # a large campaign not read yet reads no sample on its first render: no runs' spectra until picked
        chosen = p1.multiselect("Runs", runs, default=runs[: min(3, len(runs))] if read_all else [],
                                key="campaign_psd_runs", help="each run's channel is read from the store")  # fmt: skip
        psd_channel = "Z" if channel == ALL_CHANNELS else channel
        resolution = p2.number_input(
            "Resolution (Hz)", min_value=0.01, value=0.5, step=0.1, key="campaign_resolution"
        )
        fmax = p3.number_input("Show up to (Hz)", min_value=0.1, value=100.0, key="campaign_fmax")
        if not chosen:
            st.caption("Pick runs above to draw their spectra.")
        if chosen:
            with state.shown_errors("PSD"):
                mtime = cache.mtime(store)
                psds, units = {}, set()
                for name in chosen:
                    psds[name], unit = _psd(store, mtime, name, psd_channel, float(resolution))
                    units.add(unit)
                unit = units.pop() if len(units) == 1 else "mixed units"
                st.plotly_chart(figures_campaign.psd_runs_figure(psds, unit=unit, fmax_hz=fmax,
                                                                 title=f"Welch PSD of {psd_channel}"),
                                width="stretch", key="campaign_psd")  # fmt: skip

        st.subheader("A statistic against run metadata")
        if not read_all:
            st.info("Read every run (the button above) to plot a statistic against run metadata.")
            return
        xs = numeric_columns(shown)
        if not xs:
            st.info("No numeric metadata (such as speed_m_s) is set on two or more runs: set it with "
                    f"{how_to_set('speed_m_s')}.")  # fmt: skip
            return
        s1, s2 = st.columns(2)
        stat = s1.selectbox(
            "Statistic", STAT_CHOICES, format_func=lambda c: header(c, None), key="campaign_stat"
        )
        x = s2.selectbox("Against", xs, format_func=lambda c: X_LABELS.get(c, c), key="campaign_x")
        units = set(shown["unit"])
        y_label = header(
            stat, units.pop() if len(units) == 1 else "channel units"
        )  # "RMS (m/s²)", "crest factor (-)"
        plotted = shown.assign(**{x: pd.to_numeric(shown[x], errors="coerce")}).dropna(subset=[x])
        st.plotly_chart(figures_campaign.stat_against_metadata_figure(plotted, x=x, y=stat,
                                                                      x_label=X_LABELS.get(x, x), y_label=y_label),
                        width="stretch", key="campaign_scatter")  # fmt: skip
        st.caption(
            f"One point per run{' and channel' if channel == ALL_CHANNELS else ''} with {X_LABELS.get(x, x).split(' (')[0]} set "
            f"({plotted['recording'].nunique()} runs); hover a point for its run."
        )
