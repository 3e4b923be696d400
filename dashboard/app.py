"""harvib dashboard: ``streamlit run dashboard/app.py [-- --store STORE.h5]`` (or ``harvib dashboard``).

Twelve pages (``PAGES`` below), one module each under ``dashboard/views/``; the sidebar (store path, uploads) is shared.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

# `streamlit run dashboard/app.py` puts dashboard/ on sys.path, not the repository: add it.
_ROOT = str(Path(__file__).resolve().parent.parent)
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)

import streamlit as st  # noqa: E402

from dashboard import sidebar  # noqa: E402

# (module under dashboard.views, its TITLE, url path, icon): the navigation imports no page module; a page's module
# is imported when the page runs (a fresh server's first page does not wait for every page's libraries, issue 28;
# tests/dashboard/test_dashboard_serve.py checks the titles against the modules)
PAGES = [
    ("recordings", "Recordings", "recordings", ":material/table_chart:"),
    ("spectra", "Spectra", "spectra", ":material/graphic_eq:"),
    ("campaign", "Campaign", "campaign", ":material/view_list:"),
    ("model", "Model vs measurement", "model", ":material/precision_manufacturing:"),
    ("excitation", "Excitation fitting", "excitation", ":material/waves:"),
    ("optimisation", "Optimisation", "optimisation", ":material/tune:"),
    ("calibration", "Calibration", "calibration", ":material/model_training:"),
    ("test_plan", "Test plan", "test-plan", ":material/sensors:"),
    ("comfort", "Comfort (ISO 2631-1)", "comfort", ":material/airline_seat_recline_normal:"),
    ("frf", "FRF between channels", "frf", ":material/ssid_chart:"),
    ("contributions", "Source contributions", "contributions", ":material/stacked_bar_chart:"),
    ("report", "Report", "report", ":material/picture_as_pdf:"),
]


def _page_module(name: str):
    return importlib.import_module(f"dashboard.views.{name}")


def _guarded(render):
    """Run a page; an unexpected error becomes a message on the page, not a traceback."""

    def run() -> None:
        try:
            render()
        except Exception as exc:  # noqa: BLE001 - the page must never show a traceback
            st.error(f"This page hit an unexpected error: {type(exc).__name__}: {exc}")

    return run


def main(page: str | None = None) -> None:
    """Draw the app; ``page`` runs one page directly (used by the AppTest tests)."""
    st.set_page_config(page_title="harvib", page_icon=":material/agriculture:", layout="wide")
    sidebar.render()
    if page is not None:
        _guarded(_page_module(page).render)()
        return
    pages = []
    for i, (module, title, url, icon) in enumerate(PAGES):
        fn = _guarded(lambda module=module: _page_module(module).render())  # imported when the page runs
        fn.__name__ = f"page_{module}"  # st.Page derives identity from the callable's name
        pages.append(st.Page(fn, title=title, url_path=url, icon=icon, default=i == 0))
    st.navigation(pages).run()


if __name__ == "__main__":
    main()
