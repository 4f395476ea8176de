"""Render time per frame of the built-in simulator's cameras.

    python benchmarks/render.py [--frames 30]

Renders the dolly-zoom scene (desert, a person and a cactus) from its start pose with the
lens sharp (35 mm f/4, everything within 1.5 px) and defocused (200 mm f/1.4 focused at 15 m,
background and foreground layers blurred), at full and half internal scale, and the RGB-D
perception camera.  Prints JSON with the median and 90th percentile wall time per frame (ms)
the CPU time per frame and the machine's load average, since wall time depends on what else runs.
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

from runtime.sim import Simulator  # noqa: E402
from tests.plans import dolly_zoom_plan  # noqa: E402

LENSES = {
    'sharp_35mm_f4': (0.035, 8.0, 4.0),
    'defocused_200mm_f1.4': (0.2, 15.0, 1.4),
}


def time_frames(render, frames: int) -> dict[str, float]:
    """Median and p90 wall time (ms) of ``frames`` calls after one warm-up, and the mean CPU time (ms).

    The CPU time (all threads of this process) does not grow when other processes share the
    cores; the wall time does.
    """
    render()
    times = []
    cpu0 = time.process_time()
    for _ in range(frames):
        t0 = time.perf_counter()
        render()
        times.append(time.perf_counter() - t0)
    cpu_ms = (time.process_time() - cpu0) / frames * 1e3
    ms = np.array(times) * 1e3
    return {'median_ms': round(float(np.median(ms)), 2), 'p90_ms': round(float(np.percentile(ms, 90)), 2),
            'cpu_ms': round(cpu_ms, 2)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--frames', type=int, default=30)
    args = parser.parse_args(argv)
    plan = dolly_zoom_plan()
    out: dict[str, object] = {
        'image_px': [plan.camera.image_width_px, plan.camera.image_height_px],
        'perception_px': [plan.depth_camera.image_width_px, plan.depth_camera.image_height_px],
        'cpu_count': os.cpu_count(),
        'load_average_before': [round(x, 2) for x in os.getloadavg()],
    }
    for scale in (1.0, 0.5):
        sim = Simulator(plan, seed=0, render_scale=scale)
        for name, (f, F, A) in LENSES.items():
            v = sim.vehicle
            v.focal_length_m, v.focus_distance_m, v.aperture_fnum = f, F, A
            out[f'cine_{name}_scale_{scale}'] = time_frames(sim.render_cine, args.frames)
        if scale == 1.0:
            out['perception'] = time_frames(sim.render_perception, args.frames)
    out['load_average_after'] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
