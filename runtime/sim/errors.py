"""Errors of the built-in simulator."""

from __future__ import annotations


class SimError(ValueError):
    """A scene, vehicle or camera the simulator cannot simulate (the message names the value)."""


__all__ = ['SimError']
