"""Damaged bags: a killed recording, a truncated file, a missing topic, garbage, an unknown type."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from rosbags.convert import convert

from runtime.bag import BagError, bag_info, read_flight, recover
from runtime.replay import ReplayError, replay
from runtime.tick import Tick
from shotlang.plan import Plan
from tests.runtime.bag.conftest import record

ROOT = Path(__file__).resolve().parents[3]

_KILLED = '''
import sys, time
from tests.plans import dolly_zoom_plan
from tests.runtime.bag.flights import T0_NS, ticks
from runtime.bag import Recorder
plan = dolly_zoom_plan()
rec = Recorder(sys.argv[1], plan, start_time_ns=T0_NS, storage=sys.argv[2] if len(sys.argv) > 2 else 'mcap')
rec.open()
for i, tick in enumerate(ticks(plan, 6.0)):
    rec.write_tick(tick)
    if i == 11:
        print('12 ticks written', flush=True)
        time.sleep(60)
'''


_INTERRUPTED = '''
import sys, time
from tests.plans import dolly_zoom_plan
from tests.runtime.bag.flights import T0_NS, ticks
from runtime.bag import Recorder
plan = dolly_zoom_plan()
with Recorder(sys.argv[1], plan, start_time_ns=T0_NS) as rec:
    for i, tick in enumerate(ticks(plan, 6.0, frames=False)):
        rec.write_tick(tick)
        if i == 4:
            print('5 ticks written', flush=True)
            time.sleep(60)
'''


def _run_and_signal(code: str, bag: Path, ready: str, sig: int, *args: str) -> None:
    env = {**os.environ, 'PYTHONPATH': str(ROOT)}
    proc = subprocess.Popen([sys.executable, '-c', code, str(bag), *args], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, cwd=ROOT, env=env)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == ready
    finally:
        proc.send_signal(sig)
        proc.wait(timeout=30)


def _without(src: Path, dst: Path, *topics: str) -> Path:
    convert(srcs=[src], dst=dst, dst_storage='mcap', dst_version=9, compress=None, compress_mode='file',
            default_typestore=None, typestore=None, exclude_topics=list(topics), include_topics=[],
            exclude_msgtypes=[], include_msgtypes=[])
    return dst


def _truncated(src: Path, dst: Path, fraction: float) -> Path:
    dst.mkdir()
    data = (src / f'{src.name}.mcap').read_bytes()
    (dst / 'cut.mcap').write_bytes(data[: int(len(data) * fraction)])
    return dst


@pytest.fixture(scope='module')
def killed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A recording SIGKILLed after its 12th tick."""
    bag = tmp_path_factory.mktemp('killed') / 'flight'
    _run_and_signal(_KILLED, bag, '12 ticks written', signal.SIGKILL)
    return bag


def test_killed_sqlite3_recording_replays_what_was_committed(tmp_path: Path) -> None:
    bag = tmp_path / 'db'
    _run_and_signal(_KILLED, bag, '12 ticks written', signal.SIGKILL, 'sqlite3')
    res = replay(bag, report=False)
    assert len(res.ticks) == 12 and 'bag was not closed' in res.problems[0]


def test_ctrl_c_closes_the_bag_so_it_reads_without_recovery(tmp_path: Path) -> None:
    bag = tmp_path / 'interrupted'
    _run_and_signal(_INTERRUPTED, bag, '5 ticks written', signal.SIGINT)
    flight = read_flight(bag)
    assert (bag / 'metadata.yaml').exists()
    assert (len(flight.ticks), flight.problems) == (5, [])


def test_killed_recording_leaves_no_metadata_but_its_data(killed: Path) -> None:
    assert sorted(p.name for p in killed.iterdir()) == ['flight.mcap']


def test_killed_recording_is_recovered_up_to_the_last_tick(killed: Path, tmp_path: Path) -> None:
    rec = recover(killed, tmp_path / 'fixed')
    flight = read_flight(rec.path, frames=False)
    assert len(flight.ticks) == 12 and flight.ticks[-1].t_s == pytest.approx(3.3)
    assert rec.bytes_skipped == 0


def test_killed_recording_replays_with_one_line_saying_so(killed: Path, plan: Plan) -> None:
    res = replay(killed)
    assert len(res.ticks) == 12
    assert len(res.problems) == 1 and 'bag was not closed or is truncated' in res.problems[0]
    assert str(killed) in res.problems[0]


def test_bag_truncated_in_the_middle_replays_what_was_read(recorded: Path, tmp_path: Path) -> None:
    cut = _truncated(recorded, tmp_path / 'cut', 0.5)
    res = replay(cut)
    assert 20 <= len(res.ticks) <= 30  # about half of the 50 ticks; the one cut through is lost
    assert res.skipped_bytes > 0
    assert 'truncated record at byte' in res.problems[0]


def test_bag_with_its_lens_topic_removed_replays_with_the_plan_lens(recorded: Path, tmp_path: Path) -> None:
    bag = _without(recorded, tmp_path / 'nolens', '/lens')
    res = replay(bag, report=False)
    assert len(res.ticks) == 50
    assert res.problems == [f"{bag}: topic /lens missing: lens taken as fixed at the plan's start values"]
    assert res.ticks[0].vehicle.focal_length_m == pytest.approx(0.035)  # the plan's initial focal length


def test_bag_with_its_odometry_removed_says_so_in_one_error(recorded: Path, tmp_path: Path) -> None:
    bag = _without(recorded, tmp_path / 'noodom', '/drone/odom')
    with pytest.raises(ReplayError, match='topic /drone/odom missing: vehicle states unknown'):
        replay(bag, report=False)


def test_bag_without_truth_replays_against_the_estimates(recorded: Path, tmp_path: Path) -> None:
    bag = _without(recorded, tmp_path / 'notruth', '/targets/truth')
    res = replay(bag, report=False)
    assert res.ticks[0].targets_true == () and len(res.ticks[0].targets_est) == 1


def test_garbage_file_is_one_clear_error(tmp_path: Path) -> None:
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not a bag at all' * 10)
    with pytest.raises(BagError, match=r'junk\.mcap.*not an MCAP file'):
        read_flight(junk)


def test_missing_bag_is_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ReplayError, match='no such bag'):
        replay(tmp_path / 'nothing')


def test_undecodable_message_is_skipped_with_a_line(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Writer

    from runtime.bag.types import typestore

    bad = tmp_path / 'bad'
    with Writer(bad, version=9) as w:
        conn = w.add_connection('/drone/odom', 'nav_msgs/msg/Odometry', typestore=typestore())
        w.write(conn, 1, b'\x00\x01\x00\x00' + b'\xff' * 3)
    flight = read_flight(bad)
    assert flight.skipped_messages == 1
    assert any('topic /drone/odom: unreadable messages skipped' in p for p in flight.problems)


def test_bag_info_of_a_killed_recording_warns_and_lists_what_is_there(killed: Path) -> None:
    text = bag_info(killed)
    assert 'script:   dolly-zoom' in text and 'warning:' in text
    assert any(line.split()[:2] == ['/drone/odom', '12'] for line in text.splitlines())


def test_topic_of_an_unexpected_type_is_skipped_with_a_line(tmp_path: Path, plan: Plan) -> None:
    from rosbags.rosbag2 import Writer

    from runtime.bag.types import typestore

    bag = tmp_path / 'pose'
    with Writer(bag, version=9) as w:
        w.add_connection('/drone/odom', 'geometry_msgs/msg/PoseStamped', typestore=typestore())
    with pytest.raises(ReplayError, match="/drone/odom has type 'geometry_msgs/msg/PoseStamped', expected "
                                          "nav_msgs/msg/Odometry for odom; skipped"):
        replay(bag, plan, report=False)


def test_corrupt_chunk_in_a_closed_bag_is_skipped_and_the_rest_replays(recorded: Path, tmp_path: Path) -> None:
    bad = tmp_path / 'bad'
    shutil.copytree(recorded, bad)
    mcap = bad / 'flight.mcap'
    data = bytearray(mcap.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)  # zeros inside a compressed chunk: it no longer decodes
    mcap.write_bytes(bytes(data))
    res = replay(bad, report=False)
    assert 47 <= len(res.ticks) <= 49  # one tick per chunk: the corrupt one (and its neighbours at most) lost
    assert any('damaged inside: 1 corrupt chunk(s) skipped' in p for p in res.problems)
    assert res.skipped_bytes > 0
