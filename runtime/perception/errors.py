"""Errors raised by the perception package."""

from __future__ import annotations


class PerceptionError(Exception):
    """Invalid perception input or configuration (a detector that cannot run, a bad frame)."""


class DetectorUnavailableError(PerceptionError):
    """A detection backend cannot be built here (missing model file, missing OpenCV module)."""
