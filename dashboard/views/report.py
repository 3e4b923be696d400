"""Report page (being built)."""

import streamlit as st

TITLE = "Report"


def render() -> None:
    st.title(TITLE)
    st.info("This page is not available yet.")
