"""The base layer: error types and small shared helpers (units, JSON conversion, RMS).

Imports nothing of harvib's other packages; everything else may import it (docs/architecture.md).
"""
