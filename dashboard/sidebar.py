"""The sidebar every page shares: the store path box, the upload of DHDAS exports, and the model file.

Drawn by the entrypoint (``dashboard/app.py``) before the page, so its widgets keep their values on every page
(Streamlit's "widgets in multipage apps", option 1); pages read what it chose from ``dashboard.session``.
"""

from __future__ import annotations

import os

import streamlit as st

from dashboard import cache, safety, state
from dashboard.session import Session, session
from harvib.base.errors import HarvibError

UPLOAD_TYPES = ["txt", "asc", "mat", "uff", "unv", "csv"]


def render() -> None:
    """The store and the model, drawn once in the sidebar."""
    with st.sidebar:
        _store()
        _model()
        _uploads()


def _store() -> None:
    """The store path box."""
    st.header("Campaign store")
    if not Session.store_path.is_set():
        session.store_path = state.initial_store_path()
    if session.pending_store is not None:  # set by an ingest below, applied before the widget exists
        session.store_path = session.pending_store
        del session.pending_store
    st.text_input(
        "Store file (.h5)",
        key=Session.store_path.key,
        help="Path of the campaign HDF5 store (harvib ingest ... --store PATH).",
    )


def _uploads() -> None:
    """Export upload + ingest button, and the result of the last ingest."""
    st.header("Upload exports")
    uploads = st.file_uploader(
        "Upload DHDAS exports",
        type=UPLOAD_TYPES,
        accept_multiple_files=True,
        key="upload_exports",
        help="TXT, ASC, MAT, UFF 58 or CSV exports; they are ingested into the store.",
    )
    fs = st.number_input(
        "Sample rate if the file lacks one (Hz, 0 = from file)",
        min_value=0.0,
        value=0.0,
        step=100.0,
        key="upload_fs",
    )
    if uploads and st.button("Ingest uploads", key="ingest_uploads"):
        # A bad file is an outcome; a store that cannot be opened or written is an error message.
        with st.spinner(f"Ingesting {len(uploads)} file(s)…"), state.shown_errors("ingest"):
            chosen = state.current_store()  # refused (a message) if outside the root folder
            target = chosen or state.upload_store_path()
            session.ingest_outcomes = state.ingest_bytes(uploads, target, fs=fs or None)
            if not chosen:
                session.pending_store = target
                st.rerun()
    for o in session.ingest_outcomes:  # names as text: an upload name is not Markdown
        if o.ok:
            st.success(safety.plain(o.message))
            for w in o.warnings:
                st.warning(safety.plain(w))
        else:
            st.error(safety.plain(o.message))


def _model() -> None:
    """The model file every model page uses (default: the paper's model), or an uploaded TOML: loaded into
    ``session.model`` (None, with the reason shown here, when it cannot be read)."""
    from toolkit.model import PAPER_MODEL_PATH, load_model_text

    st.header("Model")
    path = st.text_input("Model file (TOML)", value=str(PAPER_MODEL_PATH), key=Session.model_path.key)
    upload = st.file_uploader("…or upload a model file", type=["toml"], key=Session.model_upload.key)
    session.model, session.model_problem = None, None
    try:
        if upload is not None:
            session.model = load_model_text(upload.getvalue().decode("utf-8"), source=upload.name)
        elif not os.path.exists(path):
            session.model_problem = f"{path}: no such model file"
        else:
            session.model = cache.model_file(path)
    except HarvibError as exc:
        session.model_problem = str(exc)
    except UnicodeDecodeError as exc:
        session.model_problem = f"{upload.name}: not a UTF-8 text file ({exc})"
    if session.model_problem:
        st.error(safety.plain(session.model_problem))
    if session.model is not None:
        st.caption(
            safety.plain(f"Model {session.model.name!r} ({upload.name if upload is not None else path})")
        )


def model() -> object | None:
    """The sidebar's model, or None after asking on the page for one (the sidebar says what is wrong)."""
    if session.model is None:
        st.info(
            safety.plain(f"No model loaded ({session.model_problem}): choose a model file in the sidebar.")
        )
    return session.model
