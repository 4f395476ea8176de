"""Errors of the MPC: invalid plans or inputs (solver failures are a status, not an error)."""

from __future__ import annotations


class MpcError(Exception):
    """The plan or the inputs given to the MPC cannot be used (a wrong shape, an unknown target)."""


__all__ = ['MpcError']
