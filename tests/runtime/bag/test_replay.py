"""Replay scores a bag with the dry-run's metrics: same numbers from the bag as from the Ticks."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from runtime.bag import export_ros1
from runtime.replay import ReplayError, bag_main, replay
from shotlang.cli import main as shot
from runtime.report.metrics import summarize
from runtime.tick import Tick
from shotlang.plan import Plan


def mismatches(a: Any, b: Any, rel: float = 0.01, path: str = '') -> list[str]:
    """Paths where two summaries differ by more than ``rel`` (numbers) or at all (anything else)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [m for k in sorted(set(a) | set(b) - {'run'}) if k != 'run'
                for m in mismatches(a.get(k), b.get(k), rel, f'{path}/{k}')]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f'{path}: {len(a)} != {len(b)} items']
        return [m for i, (x, y) in enumerate(zip(a, b, strict=True)) for m in mismatches(x, y, rel, f'{path}[{i}]')]
    if isinstance(a, float | int) and isinstance(b, float | int) and not isinstance(a, bool):
        ok = math.isclose(a, b, rel_tol=rel, abs_tol=1e-6)
        return [] if ok else [f'{path}: {a} != {b}']
    return [] if a == b else [f'{path}: {a!r} != {b!r}']


def test_mismatches_finds_a_two_percent_difference() -> None:
    assert mismatches({'a': [1.0, {'b': 100.0}]}, {'a': [1.0, {'b': 102.0}]}) == ['/a[1]/b: 100.0 != 102.0']


def test_replay_reproduces_the_metrics_of_the_recorded_ticks(recorded: Path, plan: Plan,
                                                             flight_ticks: list[Tick]) -> None:
    res = replay(recorded, report=False)
    assert res.summary is not None
    assert mismatches(summarize(plan, flight_ticks), res.summary) == []
    assert res.summary['run']['source'] == 'replay' and res.problems == []


def test_replay_uses_the_plan_stored_in_the_bag(recorded: Path, plan: Plan) -> None:
    assert replay(recorded, report=False).plan == plan


def test_replay_writes_report_and_summary(recorded: Path, tmp_path: Path) -> None:
    res = replay(recorded, out_dir=tmp_path / 'out')
    summary = json.loads((tmp_path / 'out' / 'summary.json').read_text())
    assert (tmp_path / 'out' / 'report.html').exists()
    assert summary['run']['ticks'] == 50 and res.summary == summary
    # Key frames come from the recorded cine frames: 5, 50 and 95 % of the 12 s cowboy shot (the 15 s flight
    # ends before 5 % of the zoom, at 15 s).
    assert sorted(p.name for p in (tmp_path / 'out').glob('keyframe_*.png')) == [
        'keyframe_01_cowboy-shot_0000.6s.png', 'keyframe_01_cowboy-shot_0006.0s.png',
        'keyframe_01_cowboy-shot_0011.4s.png']


def test_ros1_export_replays_to_the_same_metrics(recorded: Path, tmp_path: Path, plan: Plan,
                                                 flight_ticks: list[Tick]) -> None:
    ros1 = export_ros1(recorded, tmp_path / 'flight.bag')
    res = replay(ros1, report=False)
    assert mismatches(summarize(plan, flight_ticks), res.summary) == []


def test_replay_without_a_stored_plan_needs_a_script(tmp_path: Path, recorded: Path) -> None:
    from tests.runtime.bag.test_damage import _without

    bag = _without(recorded, tmp_path / 'noplan', '/shot/plan')
    with pytest.raises(ReplayError, match=r'no plan stored in the bag \(/shot/plan\); give the SCRIPT'):
        replay(bag, report=False)


def test_cli_replay_prints_one_error_line_for_a_missing_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert shot(['replay', str(tmp_path / 'none'), '-o', str(tmp_path / 'o')]) == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('error: ') and 'no such bag' in err


def test_cli_replay_writes_the_report(recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert shot(['replay', str(recorded), '-o', str(tmp_path / 'o')]) == 0
    assert 'replayed 50 ticks' in capsys.readouterr().out and (tmp_path / 'o' / 'summary.json').exists()


def test_cli_bag_info_lists_topics(recorded: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert bag_main(['info', str(recorded)]) == 0
    out = capsys.readouterr().out
    assert 'script:   dolly-zoom' in out and 'duration: 14.700 s' in out
    assert any(line.split() == ['/lens', '50', 'shotlang_msgs/msg/LensState'] for line in out.splitlines())


@pytest.fixture(scope='module')
def dry(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 4.5 s dry-run of the cowboy shot in the simulator (image perception, MPC, low level, bag with images)."""
    from runtime.dryrun import dry_run
    from tests.plans import cowboy_shot_plan

    out = tmp_path_factory.mktemp('dry')
    res = dry_run(cowboy_shot_plan(), out, video=False, progress=False, duration_s=4.5, perception='images',
                  bag_images=True)
    assert res.bag is not None
    return out


def test_replay_of_a_dry_run_reproduces_its_summary(dry: Path) -> None:
    recorded_summary = json.loads((dry / 'summary.json').read_text())
    bag = next(p for p in dry.iterdir() if p.is_dir())
    res = replay(bag, report=False)
    assert mismatches(recorded_summary, res.summary) == []


def test_rerun_mpc_of_a_dry_run_finds_the_flown_plans_again(dry: Path) -> None:
    bag = next(p for p in dry.iterdir() if p.is_dir())
    res = replay(bag, report=False, rerun_mpc=True)
    assert res.rerun_mpc is not None and res.rerun_mpc['ticks'] == 15
    # Same states, same targets, same solver: the re-solved plans sit on the recorded ones.
    assert res.rerun_mpc['departure_from_recorded_plan_m']['max'] < 0.05


def test_perception_rerun_on_recorded_frames_finds_the_actor(dry: Path) -> None:
    bag = next(p for p in dry.iterdir() if p.is_dir())
    res = replay(bag, report=False, perception=True)
    errors = [float(np.linalg.norm(t.targets_est[0].p_world - t.targets_true[0].p_world))
              for t in res.ticks if t.targets_est]
    assert len(errors) == 15 and [len(t.detections) for t in res.ticks] == [1] * 15  # one box in every frame
    assert float(np.median(errors)) < 0.2  # the actor is 12 m away; the tracker lands within 20 cm


def test_unavailable_detector_is_one_replay_error(recorded: Path) -> None:
    with pytest.raises(ReplayError, match='--perception on .*flight: '):
        replay(recorded, report=False, perception=True, detector='no-such-detector')


def test_bad_topic_map_is_a_replay_error(recorded: Path) -> None:
    with pytest.raises(ReplayError, match="topic map entry 'odom': expected role=/topic"):
        replay(recorded, report=False, topic_map=['odom'])


def test_cli_bag_export_writes_a_ros1_bag(recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / 'take.bag'
    assert bag_main(['export', str(recorded), str(out)]) == 0
    assert out.is_file() and out.read_bytes()[:13] == b'#ROSBAG V2.0\n'


def test_cli_bag_export_refuses_a_name_without_bag_suffix(recorded: Path, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    assert bag_main(['export', str(recorded), str(tmp_path / 'take.mcap')]) == 1
    assert 'a ROS 1 bag must be named *.bag' in capsys.readouterr().err


def test_cli_bag_recover_reports_what_it_salvaged(recorded: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (recorded / 'flight.mcap').read_bytes()
    (cut / 'cut.mcap').write_bytes(data[: len(data) // 2])
    assert bag_main(['recover', str(cut), str(tmp_path / 'fixed')]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f'{tmp_path / "fixed"}: ') and 'messages recovered' in out and 'truncated record' in out


def test_replay_against_another_script_names_sequences_from_that_script(recorded: Path) -> None:
    from tests.plans import cowboy_shot_plan

    res = replay(recorded, cowboy_shot_plan(duration_s=20.0), report=False)
    assert {t.segment for t in res.ticks} == {'cowboy-shot'}  # the flown plan switched to 'dolly-zoom' at 12 s
    assert res.summary is not None and [s['ticks'] for s in res.summary['sequences']] == [50]
