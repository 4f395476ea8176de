"""Flight report: metrics (summary.json), plots, preview video, key frames and report.html."""

from runtime.report.errors import ReportError
from runtime.report.metrics import summarize
from runtime.report.report import ReportPaths, write_report
from runtime.report.video import PreviewRecorder, VideoWriter, annotate

__all__ = ['PreviewRecorder', 'ReportError', 'ReportPaths', 'VideoWriter', 'annotate', 'summarize', 'write_report']
