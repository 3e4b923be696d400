"""Excitation fitting page (being built)."""

import streamlit as st

TITLE = "Excitation fitting"


def render() -> None:
    st.title(TITLE)
    st.info("This page is not available yet.")
