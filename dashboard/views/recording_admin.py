"""The Recordings page's housekeeping: run metadata, channel labels, rename, delete, history.

The same store calls as ``harvib meta``/``relabel``/``rename``/``delete``: each change is one atomic
commit recorded in the store's history (docs/store.md).
"""

from __future__ import annotations

import pandas as pd
import streamlit as st

from dashboard import cache, safety, state
from dashboard.session import session

AXES = ["X", "Y", "Z", "none"]


META_FIELDS = ("point", "speed", "field", "condition", "notes")


def _forget_view(name: str) -> None:
    """Drop the metadata form's values and the revision they showed: the next run shows the store's."""
    for key in (f"admin_rev::{name}", *(f"admin_{k}::{name}" for k in META_FIELDS)):
        st.session_state.pop(key, None)


def _changed(name: str, what: str) -> None:
    """Forget the cached listing (the store file changed) and show what was done on the next run."""
    cache.list_recordings.clear()
    _forget_view(name)
    st.session_state["_admin_done"] = f"{name}: {what}"
    st.rerun()


def render(store: str, name: str, rec) -> None:
    import ingest
    from ingest.store import StaleMetadata

    done = st.session_state.pop("_admin_done", None)
    if done:
        st.success(done)
    stale = st.session_state.pop("_admin_stale", None)
    if stale:
        st.error(safety.plain(f"metadata: {stale}"))
    row = next((r for r in cache.list_recordings(store) if r["name"] == name), None)
    if row is None:
        return
    meta = row.get("metadata", {})
    with st.expander("Metadata and housekeeping (point, speed, labels, rename, delete)"):
        db = ingest.Store(store, create=False)
        rev_key = f"admin_rev::{name}"
        if (
            rev_key not in st.session_state
        ):  # the revision the form's values come from (a stale save is refused)
            st.session_state[rev_key] = db.metadata_revision(name)
        with st.form(f"admin_meta::{name}"):
            c1, c2, c3 = st.columns(3)
            point = c1.text_input(
                "Measurement point BODY:LONG_M:LAT_M",
                value=meta.get("point") or "",
                key=f"admin_point::{name}",
            )
            speed = c2.text_input(
                "Speed (m/s)",
                value="" if meta.get("speed_m_s") is None else repr(meta["speed_m_s"]),
                key=f"admin_speed::{name}",
            )
            field = c3.text_input("Field", value=meta.get("field", ""), key=f"admin_field::{name}")
            condition = c1.text_input(
                "Condition", value=meta.get("condition", ""), key=f"admin_condition::{name}"
            )
            notes = c2.text_input("Notes", value=meta.get("notes", ""), key=f"admin_notes::{name}")
            if st.form_submit_button("Save metadata"):
                with state.shown_errors("metadata"):
                    try:
                        db.set_metadata_checked(
                            name,
                            st.session_state[rev_key],
                            point=point,
                            speed_m_s=speed,
                            field=field,
                            condition=condition,
                            notes=notes,
                        )
                    except StaleMetadata as exc:
                        cache.list_recordings.clear()
                        _forget_view(name)  # the rerun shows what the other session saved
                        st.session_state["_admin_stale"] = f"{exc} (the form now shows the saved values)"
                        st.rerun()
                    _changed(name, "metadata saved")
        channel = st.selectbox("Channel to relabel", list(rec.channel_names), key=f"admin_channel::{name}")
        ch = rec.channel(channel)
        with st.form(f"admin_relabel::{name}::{channel}"):
            c2, c3, c4 = st.columns(3)
            new_name = c2.text_input("New name", value=ch.name, key=f"admin_chname::{name}::{channel}")
            axis = c3.selectbox(
                "Axis", AXES, index=AXES.index(ch.axis or "none"), key=f"admin_axis::{name}::{channel}"
            )
            unit = c4.text_input("Unit", value=ch.unit, key=f"admin_unit::{name}::{channel}")
            if st.form_submit_button("Relabel channel"):
                labels = {
                    k: v
                    for k, v, old in (
                        ("name", new_name, ch.name),
                        ("unit", unit, ch.unit),
                        ("axis", "" if axis == "none" else axis, ch.axis),
                    )
                    if v != old
                }
                with state.shown_errors("relabel"):
                    if labels:
                        db.relabel_channel(name, channel, **labels)
                    _changed(name, f"channel {channel!r} relabelled" if labels else "nothing changed")
        c1, c2 = st.columns(2)
        with c1.form(f"admin_rename::{name}"):
            new = st.text_input("Rename the recording to", value=name, key=f"admin_rename_to::{name}")
            if st.form_submit_button("Rename") and new != name:
                with state.shown_errors("rename"):
                    final = db.rename_recording(name, new)
                    session.recording = final
                    _changed(final, f"renamed from {name!r}")
        with c2.form(f"admin_delete::{name}"):
            sure = st.checkbox(f"Yes, delete {name!r} from the store", key=f"admin_sure::{name}")
            if st.form_submit_button("Delete recording") and sure:
                with state.shown_errors("delete"):
                    db.delete_recording(name)
                    del session.recording
                    # a link to a file outside the store: only the link went (the store's note says so)
                    _changed(
                        name,
                        " ".join(["deleted.", *db.notes])
                        if db.notes
                        else "deleted (its samples are removed; see harvib compact)",
                    )
        history = db.metadata_history(name)
        if history:
            st.caption("History of changes (UTC)")
            st.dataframe(
                pd.DataFrame(history).astype(str).set_index("time_utc"), width="stretch"
            )  # text, not Markdown
