"""Errors of the recorder and the bag reader."""

from __future__ import annotations


class BagError(Exception):
    """A bag cannot be written or read: the message says what and where."""
