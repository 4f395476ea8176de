"""write_report: summary.json, the plots and report.html, all linked by relative paths."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np

from runtime import optics
from runtime.frame import CameraFrame
from runtime.report import write_report
from tests.plans import dolly_zoom_plan
from tests.runtime.report.helpers import solve, tick, vehicle


def _flight(with_frames: bool = False):
    """A drone backing away south while zooming, across the cowboy-shot/dolly-zoom switch."""
    plan = dolly_zoom_plan()
    ticks = []
    for k in range(30):
        t = 10.5 + 0.3 * k
        veh = vehicle(t, p=(0.0, -10.0 - 0.2 * k, 0.9), f_m=0.035 + 0.0007 * k)
        tk = tick(t, plan.segment_at(t).name, veh, solve(0.02 + 0.001 * k))
        if with_frames:
            K = optics.calibration_matrix(plan.camera, veh.focal_length_m)
            frame = CameraFrame(t, 'cine', np.full((540, 960, 3), 90, np.uint8), None, K, veh.R_wc, veh.p_world)
            tk = replace(tk, cine_frame=frame)
        ticks.append(tk)
    return plan, ticks


def test_report_writes_summary_plots_and_page(tmp_path):
    plan, ticks = _flight()
    paths = write_report(plan, ticks, tmp_path, video=False)
    summary = json.loads(paths.summary.read_text())
    assert [s['name'] for s in summary['sequences']] == ['cowboy-shot', 'dolly-zoom']
    assert [s['ticks'] for s in summary['sequences']] == [5, 25]
    names = sorted(p.name for p in paths.plots)
    assert names == sorted(['image_positions.png', 'depth_of_field.png', 'focal_distance.png', 'image_heights.png', 'intrinsics.png', 'motion.png',
                            'trajectory_top.png', 'trajectory_3d.png', 'cost_terms.png', 'solver.png'])
    assert all(p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' for p in paths.plots)


def test_report_page_references_only_files_that_exist_beside_it(tmp_path):
    plan, ticks = _flight(with_frames=True)
    paths = write_report(plan, ticks, tmp_path, video=True)
    page = paths.html.read_text()
    refs = re.findall(r'(?:src|href)="([^"]+)"', page)
    assert 'preview.mp4' in refs
    assert any(r.startswith('keyframe_') for r in refs)
    assert all(not r.startswith('/') and (tmp_path / r).exists() for r in refs)


def test_report_page_has_a_metrics_table_per_sequence(tmp_path):
    plan, ticks = _flight()
    page = write_report(plan, ticks, tmp_path, video=False).html.read_text()
    assert page.count('<h2>Sequence ') == 2
    assert 'actor.nose' in page and 'DoF far limit' in page


def test_report_plots_a_fixed_aperture_without_warnings(tmp_path):
    import warnings

    plan, ticks = _flight()
    cam = replace(plan.camera, aperture_fnum=replace(plan.camera.aperture_fnum, min=4.0, max=4.0, rate_max=0.0))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        paths = write_report(replace(plan, camera=cam), ticks, tmp_path, video=False)
    assert (tmp_path / 'intrinsics.png') in paths.plots
