"""harvib: vibration testing of agricultural machinery (command line and shared types)."""

__version__ = "0.1.0"
