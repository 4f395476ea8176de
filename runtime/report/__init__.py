"""Flight report: metrics (summary.json), plots, preview video and report.html."""

from runtime.report.metrics import summarize

__all__ = ['summarize']
