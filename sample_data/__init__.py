"""The bundled sample data: the paper's model file and a generated field day of DHDAS exports.

Found through ``importlib.resources`` so it works from a wheel install as well as from a checkout.
Imports nothing of harvib's (it sits at the bottom of the layers, beside ``harvib.base``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def _path(*parts: str) -> Path:
    # A wheel is installed unpacked, so the resource is a real file on disk.
    return Path(str(resources.files(__name__).joinpath(*parts)))


PAPER_MODEL = _path("harvester_paper.toml")
CAMPAIGN = _path("campaign")
