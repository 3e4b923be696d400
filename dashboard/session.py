"""The dashboard's cross-page state: one typed accessor per ``st.session_state`` key that pages share.

Streamlit keeps a session's values in ``st.session_state`` (a dict per browser session, kept across reruns
and pages; docs.streamlit.io, "Session State"). Pages read and write those values only through ``session``
below, so each shared key is named once, with its type and default::

    from dashboard.session import session
    session.recording            # the recording last picked on any page (str | None)
    session.simulation = result  # the Model page's run, offered by the Report page

A widget that stands for a shared value takes its key from here (``key=Session.store_path.key``); a key
used by one page only stays in that page. The strings are the ones the tests set (``at.session_state[...]``).
"""

from __future__ import annotations

from typing import Any, Generic, TypeVar

import streamlit as st

T = TypeVar("T")


class Key(Generic[T]):
    """One ``st.session_state`` entry read as an attribute (default when unset), set and deleted like one."""

    def __init__(self, key: str, default: T | None = None, doc: str = "") -> None:
        self.key, self.default, self.__doc__ = key, default, doc

    def __get__(self, obj, owner=None) -> Any:
        if obj is None:
            return self  # Session.store_path.key: the string, for a widget's key=
        return st.session_state.get(self.key, self.default)

    def __set__(self, obj, value: T) -> None:
        st.session_state[self.key] = value

    def __delete__(self, obj) -> None:
        st.session_state.pop(self.key, None)

    def is_set(self) -> bool:
        return self.key in st.session_state


class Session:
    """The values pages share. Each attribute is a ``Key``: ``session.X`` reads, ``session.X = v`` writes,
    ``del session.X`` forgets, ``Session.X.key`` is the string (a widget's ``key=``)."""

    # the sidebar (dashboard/sidebar.py)
    store_path = Key[str](
        "store_path", "", "Text of the sidebar's store box (a path; state.current_store checks it)."
    )
    pending_store = Key[str](
        "_pending_store", None, "Store path to put into the box on the next run (after an ingest)."
    )
    upload_store = Key[str](
        "_upload_store", None, "The temporary store of uploads made while no store was open."
    )
    ingest_outcomes = Key[list](
        "_ingest_outcomes", [], "state.IngestOutcome of each file of the last upload."
    )
    model_path = Key[str]("model_path", None, "Text of the sidebar's model file box.")
    model_upload = Key[Any](
        "model_upload", None, "The model file uploaded in the sidebar (wins over the path)."
    )
    model = Key[Any](
        "_model", None, "The toolkit Model the sidebar loaded (None: none, model_problem says why)."
    )
    model_problem = Key[str]("_model_problem", None, "Why the sidebar's model file could not be loaded.")
    # the shared pickers (dashboard/state.py)
    recording = Key[str]("recording", None, "Name of the recording last picked on any page.")
    channel = Key[str]("channel", None, "Name of the channel last picked on any page.")
    channel_axes = Key[dict](
        "_channel_axes", {}, "{channel name: axis} of the channels seen (state.same_axis)."
    )
    # results one page makes and another offers
    simulation = Key[Any]("model_simulation", None, "The Model page's SimulationResult (the Report page's).")
    simulated_dof = Key[str]("_model_dof", "", "The Model page's simulated quantity, as reports' dof.")
    tolerance_pct = Key[float]("_model_tolerance", 15.0, "The Model page's band tolerance (%).")
    optimisation = Key[Any](
        "opt_result", None, "The Optimisation page's OptimizationResult (the Report page's)."
    )

    @staticmethod
    def window_key(store: str, name: str) -> str:
        return f"window::{store}::{name}"

    def window(self, store: str, name: str) -> tuple[float, float] | None:
        """The analysis window (s) chosen for recording ``name`` of ``store`` on the Recordings page."""
        w = st.session_state.get(self.window_key(store, name))
        return (float(w[0]), float(w[1])) if w else None

    def set_window(self, store: str, name: str, window: tuple[float, float]) -> None:
        st.session_state[self.window_key(store, name)] = window


session = Session()
