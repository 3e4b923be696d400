"""PDF validation report of a test day: measurement, model validation, excitation, optimisation."""

from reports.build import ReportSummary, build_report
from reports.pdf import ReportError

__all__ = ["ReportError", "ReportSummary", "build_report"]
