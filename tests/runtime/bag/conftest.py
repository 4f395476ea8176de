"""Fixtures: a recorded test flight (hand-built Ticks of the dolly-zoom plan) shared by the bag tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from runtime.bag import Recorder
from runtime.tick import Tick
from shotlang.plan import Plan
from tests.plans import dolly_zoom_plan
from tests.runtime.bag.flights import T0_NS, ticks


@pytest.fixture(scope='session')
def plan() -> Plan:
    """The E3 dolly-zoom plan (cowboy shot 0-12 s, zoom 12-72 s)."""
    return dolly_zoom_plan()


@pytest.fixture(scope='session')
def flight_ticks(plan: Plan) -> list[Tick]:
    """15 s of ticks (50 at ΔT = 0.3 s) crossing the sequence switch at 12 s."""
    return ticks(plan, 15.0)


def record(path: Path, plan: Plan, tick_list: list[Tick], **kwargs: object) -> Path:
    """Record ``tick_list`` into a new bag at ``path``."""
    with Recorder(path, plan, start_time_ns=T0_NS, **kwargs) as rec:  # type: ignore[arg-type]
        for tick in tick_list:
            rec.write_tick(tick)
    return path


@pytest.fixture(scope='session')
def recorded(tmp_path_factory: pytest.TempPathFactory, plan: Plan, flight_ticks: list[Tick]) -> Path:
    """The test flight as an MCAP bag directory."""
    return record(tmp_path_factory.mktemp('bags') / 'flight', plan, flight_ticks)
