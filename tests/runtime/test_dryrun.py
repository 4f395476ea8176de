"""dry_run end to end: simulator, MPC, Ruckig and the report, on a few seconds of shot."""

from __future__ import annotations

import json
import re
import subprocess
from dataclasses import replace
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from runtime.dryrun import DryRunError, dry_run
from runtime.report.series import build_series
from shotlang.expr import Call, Num
from shotlang.plan import FocalLengthTerm
from tests.plans import MM, cowboy_shot_plan, dolly_zoom_plan

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope='module')
def short_run(tmp_path_factory):
    """Two seconds of the cowboy shot with a small preview video (7 ticks of 0.3 s)."""
    out = tmp_path_factory.mktemp('dry')
    return dry_run(cowboy_shot_plan(), out, seed=1, video=True, progress=False, duration_s=2.0, video_fps=5.0)


def test_dry_run_flies_the_requested_ticks(short_run):
    assert short_run.ticks == 7
    assert short_run.summary['total']['ticks'] == 7
    assert short_run.summary['run']['shot_s'] == pytest.approx(2.0)


def test_dry_run_summary_has_sane_numbers(short_run):
    total = json.loads((short_run.out_dir / 'summary.json').read_text())['total']
    nose = total['composition']['actor.nose']
    # The actor starts in view; in two seconds the drone must keep it on screen.
    assert nose['in_frame_fraction'] == 1.0
    assert 0.0 <= nose['mean_px'] < 300.0
    assert total['solver']['solves'] == 7
    assert 0.0 < total['solver']['p50_ms'] < 2000.0
    assert total['clearance']['min_target_m'] > 2.0


def test_dry_run_report_references_only_existing_files(short_run):
    page = (short_run.out_dir / 'report.html').read_text()
    refs = re.findall(r'(?:src|href)="([^"]+)"', page)
    assert 'preview.mp4' in refs
    assert all((short_run.out_dir / r).exists() for r in refs)


def test_dry_run_preview_is_h264_at_the_video_rate(short_run):
    info = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), '-hide_banner', '-i',
                           str(short_run.out_dir / 'preview.mp4')], capture_output=True, text=True).stderr
    assert 'Video: h264' in info
    # 7 ticks fly [0, 2.1) s: frames at 0, 0.2, ..., 2.0 s are 11 frames, 2.2 s at 5 fps.
    assert 'Duration: 00:00:02.20' in info


def test_dry_run_records_a_bag(short_run):
    assert short_run.bag is not None
    assert (short_run.bag / 'metadata.yaml').exists()


def test_dry_run_without_video_writes_no_video_or_key_frames(tmp_path):
    res = dry_run(cowboy_shot_plan(), tmp_path, video=False, record_bag=False, progress=False, duration_s=0.6)
    assert not (tmp_path / 'preview.mp4').exists()
    assert list(tmp_path.glob('keyframe_*.png')) == []
    assert res.report.html.exists()


def test_unknown_perception_is_a_one_line_error(tmp_path):
    with pytest.raises(DryRunError, match="perception 'lidar' must be one of truth, images"):
        dry_run(cowboy_shot_plan(), tmp_path, perception='lidar', progress=False)  # type: ignore[arg-type]


def test_dry_run_with_image_perception_tracks_the_actor(tmp_path):
    res = dry_run(cowboy_shot_plan(), tmp_path, video=False, record_bag=False, progress=False, duration_s=1.5,
                  perception='images')
    total = res.summary['total']
    assert total['solver']['holds'] == 0
    assert total['composition']['actor.hips']['in_frame_fraction'] == 1.0


def _short_dolly_zoom():
    """The E3 dolly zoom with a 20 s sweep 35 → 140 mm (5.25 mm/s, under the 7 mm/s lens rate)."""
    plan = dolly_zoom_plan()
    first, zoom = plan.segments
    zoom = replace(zoom, t1_s=zoom.t0_s + 20.0,
                   focal_length=FocalLengthTerm(Call('ramp', (Num(35 * MM), Num(140 * MM))), zoom.focal_length.weight))
    return replace(plan, segments=(first, zoom))


@pytest.mark.slow
def test_dolly_zoom_keeps_the_actor_image_height_within_five_percent(tmp_path):
    plan = _short_dolly_zoom()
    res = dry_run(plan, tmp_path, video=False, record_bag=False, progress=False)
    ser = build_series(plan, res.flight)
    m = ser.mask(1)
    h = ser.target_image_height_px['actor'][m]
    f = ser.focal_length_m[m]
    d = ser.target_distance_m['actor'][m]
    assert f[-1] > 2.5 * f[0]  # the focal length really sweeps
    assert d[-1] > 2.0 * d[0]  # and the drone backs away with it
    assert np.max(np.abs(h / h[0] - 1.0)) <= 0.05


@pytest.mark.slow
def test_e1_plane_stays_in_frame_through_all_four_sequences(tmp_path):
    from shotlang.compile import compile as compile_script
    from shotlang.load import load

    plan = compile_script(load(ROOT / 'examples' / 'e1_plane.yaml'), check=False)
    res = dry_run(plan, tmp_path, video=False, record_bag=False, progress=False)
    seqs = res.summary['sequences']
    assert len(seqs) == 4
    plane = [t.name for t in plan.targets if t.cls == 'plane'][0]
    assert [s['targets'][plane]['in_frame_fraction'] for s in seqs] == [1.0, 1.0, 1.0, 1.0]


def test_a_failing_stage_is_reported_as_one_line(tmp_path):
    with pytest.raises(DryRunError, match=r"^dry-run of 'cowboy-shot' failed: unknown solver 'magic'"):
        dry_run(cowboy_shot_plan(), tmp_path, solver='magic', progress=False, duration_s=0.3)


@pytest.mark.slow
def test_e1_plane_tracked_from_images_in_the_closed_loop_stays_within_measured_bounds(tmp_path):
    from shotlang.compile import compile as compile_script
    from shotlang.load import load

    plan = compile_script(load(ROOT / 'examples' / 'e1_plane.yaml'), check=False)
    res = dry_run(plan, tmp_path, video=False, record_bag=False, progress=False, perception='images')
    pe = res.summary['total']['perception']['targets']['plane']
    # Measured at seed 0: 1.90 m, 1.46 m/s, 9.3 deg over the 48 s, four sequences, 10 m/s turns.
    assert pe['position_rmse_m'] < 2.5
    assert pe['velocity_rmse_m_s'] < 2.0
    assert pe['yaw_rmse_deg'] < 15.0
    assert [s['targets']['plane']['in_frame_fraction'] for s in res.summary['sequences']] == [1.0, 1.0, 1.0, 1.0]


@pytest.mark.slow
def test_e5_held_still_by_a_1_mm_s_speed_bound_is_flown_by_fatrop(tmp_path):
    from shotlang.compile import compile as compile_script
    from shotlang.load import load

    plan = compile_script(load(ROOT / 'examples' / 'e5_focus_pull.yaml'), check=False)
    res = dry_run(plan, tmp_path, video=False, record_bag=False, progress=False, perception='images', solver='fast')
    solver = res.summary['total']['solver']
    # Measured: fatrop 94 of 96 ticks, Ipopt 2.  With the speed row divided by v_max² fatrop
    # answered 89: 7 ticks it never finished went to Ipopt after the 0.1 s budget.
    assert solver['solved_by'].get('fatrop', 0) >= 92
    assert solver['fallbacks'] == 0


def test_two_people_crossing_seen_from_images_never_dives_under_the_geofence_floor(tmp_path):
    from shotlang.compile import compile as compile_script
    from shotlang.load import load

    plan = compile_script(load(ROOT / 'examples' / 'two_people_crossing.yaml'), check=False)
    res = dry_run(plan, tmp_path, video=False, record_bag=False, progress=False, perception='images')
    # Framing alice at the image centre pulls the drone down towards her.  Without the terminal
    # room-to-stop rows the plan dove to 0.46 m, under the 0.5 m floor, and 5 of the 40 ticks
    # found no feasible plan (fallbacks); measured now: lowest 0.70 m, no fallback.
    z = np.array([tick.vehicle.p_world[2] for tick in res.flight])
    assert z.min() >= plan.drone.geofence.min_world[2]
    assert res.summary['total']['solver']['fallbacks'] == 0
