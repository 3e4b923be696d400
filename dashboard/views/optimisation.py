"""Optimisation page (being built)."""

import streamlit as st

TITLE = "Optimisation"


def render() -> None:
    st.title(TITLE)
    st.info("This page is not available yet.")
