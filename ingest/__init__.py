"""Ingest DHDAS (and UFF/CSV) exports into one ``Recording`` type and a campaign HDF5 ``Store``."""

from ingest.errors import IngestError, IngestWarning
from ingest.recording import Channel, Recording
from ingest.sniff import read_file, sniff_format
from ingest.store import Store

__all__ = ["Channel", "IngestError", "IngestWarning", "Recording", "Store", "read_file", "sniff_format"]
