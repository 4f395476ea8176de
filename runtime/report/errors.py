"""Errors of the report package."""

from __future__ import annotations


class ReportError(Exception):
    """The report cannot be written (ffmpeg failed, output folder unusable); one-line message."""
