"""Replay throughput as a multiple of real time, on a recorded dry-run of at least 30 s, as JSON.

Without a BAG argument it first records one: a dry-run of the E3 dolly-zoom script with camera
images in the bag (cine and perception JPEG colour, perception 32FC1 depth, zstd chunks),
image-based perception.  It then times three
replays of that bag: the metrics alone (states only, what ``summary.json`` needs), the full
``shot replay`` (cine frames decoded into key frames, plots, report.html; no video) and ``--perception`` (detection
and tracking re-run on every recorded perception frame).

Run: ``OMP_NUM_THREADS=1 python -m benchmarks.replay [BAG] [--seconds 36] [--repeat 3] [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from runtime.replay import compile_script_file, replay

EXAMPLE = Path(__file__).resolve().parents[1] / 'examples' / 'e3_dolly_zoom.yaml'


def record(out: Path, seconds: float) -> Path:
    """Dry-run the dolly zoom for ``seconds`` with images in the bag; the bag's path."""
    from runtime.dryrun import dry_run

    # video=True so the loop renders the cine frames that go into the bag beside the perception frames.
    res = dry_run(compile_script_file(EXAMPLE), out, video=True, perception='images', progress=False,
                  duration_s=seconds, bag_images=True)
    assert res.bag is not None
    return res.bag


def timed(bag: Path, repeat: int, **kwargs: Any) -> dict[str, Any]:
    """Best-of-``repeat`` wall time of one replay configuration and its ×real-time factor."""
    best, best_cpu = math.inf, math.inf
    with_report = kwargs.pop('_report', False)
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0, c0 = time.perf_counter(), time.process_time()
            res = replay(bag, out_dir=Path(tmp) / 'r' if with_report else None, **kwargs)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        best, best_cpu = min(best, wall), min(best_cpu, cpu)
    # CPU time too: on a loaded machine it says what the replay costs, wall time what it took.
    return {'ticks': len(res.ticks), 'shot_s': round(res.shot_s, 3), 'wall_s': round(best, 3),
            'cpu_s': round(best_cpu, 3), 'x_realtime_wall': round(res.shot_s / best, 1),
            'x_realtime_cpu': round(res.shot_s / best_cpu, 1), 'problems': res.problems}


def main(argv: list[str] | None = None) -> int:
    """Print the benchmark's JSON; returns 0."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('bag', nargs='?', help='bag to replay (default: record a dry-run first)')
    p.add_argument('--seconds', type=float, default=36.0, help='length of the recorded dry-run (s)')
    p.add_argument('--repeat', type=int, default=3)
    p.add_argument('--keep', default=None, help='record the dry-run into this folder and keep it')
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(args.bag) if args.bag else record(Path(args.keep or Path(tmp) / 'dry'), args.seconds)
        size_mb = sum(f.stat().st_size for f in bag.rglob('*') if f.is_file()) / 1e6 if bag.is_dir() else (
            bag.stat().st_size / 1e6)
        results = {
            'bag_mb': round(size_mb, 1),
            'cpu_threads': os.environ.get('OMP_NUM_THREADS', 'default'),
            'metrics_only': timed(bag, args.repeat, report=False),
            'full_report': timed(bag, max(1, args.repeat - 1), _report=True),
            'perception': timed(bag, 1, report=False, perception=True),
        }
    json.dump(results, sys.stdout, indent=1)
    print()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
