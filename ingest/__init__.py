"""Ingest DHDAS (and UFF/CSV) exports into one ``Recording`` type and a campaign HDF5 ``Store``."""

from ingest.errors import IngestError, IngestWarning
from ingest.merge import group_channel_files, merge_recordings
from ingest.recording import Channel, Recording
from ingest.sniff import read_file, sniff_format
from ingest.store import Store

__all__ = ["Channel", "IngestError", "IngestWarning", "Recording", "Store", "group_channel_files",
           "merge_recordings", "read_file", "sniff_format"]
