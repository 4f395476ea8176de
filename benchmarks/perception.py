"""Perception step time: detector + depth + association + filter, per frame of the perception camera.

    python benchmarks/perception.py [--frames 100] [--out perception.json]

Renders the RGB-D perception camera's frames (640×360) beforehand, untimed: the E1 plane seen
from 25 m abeam, and the two persons crossing seen from the drone's start.  Then, per detector
(the simulator's colour detector on both scenes, OpenCV's HOG people detector on the persons),
times each step of a fresh tracker: ``detect`` and ``tracker.update`` (depth, back-projection,
body-model correction, association, Kalman filter, predictions).  Prints JSON with the median,
90th and 99th percentile wall time (ms), the mean CPU time (ms) and the load average (the
machine is shared: wall time grows with the load, CPU time does not).  The paper reports
373 ± 104 ms for its perception (YOLO on an embedded board).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from runtime.frame import CameraFrame  # noqa: E402
from runtime.perception import DetectorUnavailableError, HogPersonDetector, SimColorDetector, Tracker  # noqa: E402
from runtime.sim.renderer import Renderer  # noqa: E402
from runtime.sim.scene import Scene  # noqa: E402
from runtime.state import VehicleState  # noqa: E402
from shotlang.plan import Plan  # noqa: E402
from tests.runtime.perception.simrun import abeam, example_plan, look_from  # noqa: E402


def render_frames(plan: Plan, path, frames: int) -> list[CameraFrame]:
    """``frames`` perception frames at the plan's ΔT along ``path(t, targets) -> (p_cam, R_wc)``."""
    scene, renderer = Scene(plan), Renderer(plan, seed=0)
    out = []
    for k in range(frames):
        t = k * plan.controller.dt_s
        truth = scene.target_states(t)
        cam, R = path(t, truth)
        vehicle = VehicleState(t, cam, np.zeros(3), R, plan.camera.focal_length_m.initial, 25.0, 8.0)
        out.append(renderer.render_perception(vehicle, truth))
    return out


def _stats(ms: list[float]) -> dict[str, float]:
    a = np.asarray(ms)
    return {'p50_ms': round(float(np.median(a)), 2), 'p90_ms': round(float(np.percentile(a, 90)), 2),
            'p99_ms': round(float(np.percentile(a, 99)), 2), 'max_ms': round(float(a.max()), 2)}


def time_steps(plan: Plan, detector, frames: list[CameraFrame]) -> dict[str, object]:
    """Wall time of detect, update and their sum per frame, with a fresh tracker (one warm-up frame)."""
    tracker = Tracker(plan)
    detector.detect(frames[0])
    det_ms, upd_ms, tot_ms, found = [], [], [], []
    cpu0 = time.process_time()
    for frame in frames:
        t0 = time.perf_counter()
        dets = detector.detect(frame)
        t1 = time.perf_counter()
        tracker.update(frame.stamp_s, frame, dets)
        t2 = time.perf_counter()
        det_ms.append((t1 - t0) * 1e3)
        upd_ms.append((t2 - t1) * 1e3)
        tot_ms.append((t2 - t0) * 1e3)
        found.append(len(dets))
    cpu_ms = (time.process_time() - cpu0) / len(frames) * 1e3
    return {'detect': _stats(det_ms), 'depth_and_filter': _stats(upd_ms), 'step': _stats(tot_ms),
            'step_cpu_mean_ms': round(cpu_ms, 2), 'detections_per_frame': round(float(np.mean(found)), 2)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--frames', type=int, default=100)
    parser.add_argument('--out', type=Path, default=None, help='also write the JSON here')
    args = parser.parse_args(argv)
    plane = example_plan('e1_plane')
    persons = example_plan('two_people_crossing')
    cam = np.asarray(persons.drone.start_position_world, dtype=float)
    plane_frames = render_frames(plane, abeam(), args.frames)
    person_frames = render_frames(
        persons, lambda t, truth: (cam, look_from(cam, np.mean([s.p_world for s in truth], axis=0))), args.frames)
    dc = plane.depth_camera
    out: dict[str, object] = {
        'perception_px': [dc.image_width_px, dc.image_height_px],
        'frames': args.frames,
        'cpu_count': os.cpu_count(),
        'load_average_before': [round(x, 2) for x in os.getloadavg()],
        'sim_detector_plane': time_steps(plane, SimColorDetector(plane.targets), plane_frames),
        'sim_detector_two_persons': time_steps(persons, SimColorDetector(persons.targets), person_frames),
    }
    try:
        out['hog_two_persons'] = time_steps(persons, HogPersonDetector(), person_frames)
    except DetectorUnavailableError as exc:
        out['hog_two_persons'] = {'unavailable': str(exc)}
    out.update({
        'load_average_after': [round(x, 2) for x in os.getloadavg()],
        'paper_perception_ms': {'mean': 373, 'std': 104, 'board': 'embedded (YOLO)'},
    })
    text = json.dumps(out, indent=1)
    print(text)
    if args.out is not None:
        args.out.write_text(text + '\n', encoding='utf-8')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
