"""``shot dry-run``: fly a compiled shot closed loop in the built-in simulator and write its report.

The simulator is both source and sink of :mod:`runtime.loop`; the MPC and the Ruckig low level
are the ones a real flight uses.  Cine frames are rendered only when the preview video (or
perception from images) needs them, at the video rate, and streamed to ffmpeg so memory stays
flat however long the shot is.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from runtime.loop import Estimator, ImageEstimator, LoopError, TruthEstimator, run
from runtime.report import ReportError, ReportPaths, write_report
from runtime.report.video import PreviewRecorder
from runtime.tick import Tick
from shotlang.plan import Plan

Perception = Literal['truth', 'images']
PERCEPTIONS = ('truth', 'images')

#: Frame rate of the preview video (Hz).
VIDEO_FPS = 10.0


class DryRunError(Exception):
    """The dry-run could not fly or report the shot (one-line message, for the CLI)."""


@dataclass
class DryRunResult:
    """What a dry-run produced and how long it took."""

    out_dir: Path
    report: ReportPaths
    summary: dict[str, Any]
    ticks: int
    shot_s: float
    wall_s: float
    bag: Path | None = None
    #: The flight's ticks, without images.
    flight: list[Tick] = field(default_factory=list)

    @property
    def realtime_ratio(self) -> float:
        """Wall time over flown shot time: below 1 is faster than real time."""
        return self.wall_s / self.shot_s if self.shot_s > 0 else float('inf')


_STAGE_ERRORS = (('runtime.mpc.errors', 'MpcError'), ('runtime.sim.errors', 'SimError'),
                 ('runtime.lowlevel', 'LowLevelError'), ('runtime.perception.errors', 'PerceptionError'),
                 ('runtime.bag.errors', 'BagError'))


def _project_errors() -> tuple[type[BaseException], ...]:
    """Error classes of the runtime stages that a dry-run turns into one-line messages.

    Only modules already imported can have raised, so none is imported here (perception pulls
    in onnxruntime, seconds of start-up a truth dry-run does not need).
    """
    errors: list[type[BaseException]] = [LoopError, ReportError]
    for module, name in _STAGE_ERRORS:
        cls = getattr(sys.modules.get(module), name, None)
        if isinstance(cls, type) and issubclass(cls, BaseException):
            errors.append(cls)
    return tuple(errors)


def _estimator(plan: Plan, perception: str, detector: str, model_path: str | None,
               names_path: str | None) -> Estimator:
    if perception == 'truth':
        return TruthEstimator(plan)
    from runtime.perception import Tracker, make_detector

    return ImageEstimator(make_detector(detector, plan, model_path, names_path), Tracker(plan))


class _Progress:
    """tqdm bar over the ticks, showing the sequence, sim time and solve time."""

    def __init__(self, total: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=total, unit='tick', disable=not enabled, dynamic_ncols=True, leave=True)

    def __call__(self, tk: Tick) -> None:
        solve_ms = f'{tk.solve.solve_time_s * 1e3:.0f}' if tk.solve is not None else 'hold'
        self.bar.set_postfix_str(f'{tk.segment} t={tk.t_s:5.1f}s solve={solve_ms}ms', refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def _bag_callback(plan: Plan, path: Path, images: bool) -> tuple[Callable[[Tick], None], Callable[[], None]]:
    """The bag recorder as an on_tick callback (images stripped unless asked: they dominate the size)."""
    from runtime.bag import Recorder

    if path.exists() and (path / 'metadata.yaml').exists():
        # The bag of an earlier dry-run into the same folder; everything else there is rewritten too.
        shutil.rmtree(path)
    rec = Recorder(path, plan, image_format='compressed')
    rec.open()

    def write(tk: Tick) -> None:
        rec.write_tick(tk if images else replace(tk, cine_frame=None, perception_frame=None))

    return write, rec.close


def dry_run(plan: Plan, out_dir: Path | str, seed: int = 0, video: bool = True, perception: Perception = 'truth',
            record_bag: bool = True, progress: bool = True, duration_s: float | None = None,
            detector: str = 'sim', video_fps: float = VIDEO_FPS, solver: str | None = None, native: bool = False,
            bag_images: bool = False, render_scale: float = 1.0, model_path: str | None = None,
            names_path: str | None = None) -> DryRunResult:
    """Fly ``plan`` in the simulator and write report.html, summary.json, preview.mp4, key frames.

    ``duration_s`` flies only the first seconds of the shot (tests, quick looks); ``solver``
    overrides the plan's solver choice; ``native`` compiles the solver's functions with gcc (cached,
    see ``runtime.mpc.native``); ``record_bag`` also writes the flight as a ROS 2 bag in
    DIR/flight (states, plans and detections; camera images too with ``bag_images``).
    ``render_scale`` < 1 draws the simulator's images at that fraction of their resolution and
    scales them up (a faster, softer preview).  ``model_path`` and ``names_path`` are the ONNX
    model and class-names file of the 'yolo' detector.
    Raises DryRunError with a one-line message when a stage fails.
    """
    if perception not in PERCEPTIONS:
        msg = f'perception {perception!r} must be one of {", ".join(PERCEPTIONS)}'
        raise DryRunError(msg)
    if duration_s is not None and duration_s <= 0:
        msg = f'duration {duration_s!r} s must be > 0'
        raise DryRunError(msg)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        msg = f'cannot create output folder {str(out)!r}: {exc.strerror}'
        raise DryRunError(msg) from None
    shot_s = min(plan.duration_s, duration_s) if duration_s is not None else plan.duration_s
    closers: list[Callable[[], Any]] = []
    preview: PreviewRecorder | None = None
    bar: _Progress | None = None
    try:
        from runtime.lowlevel import LowLevel
        from runtime.mpc import Controller
        from runtime.sim import Simulator

        sim = Simulator(plan, seed=seed, render_scale=render_scale)
        controller = Controller(plan, solver=solver, native=native,
                                log=(lambda line: print(line, file=sys.stderr)) if progress else None)
        lowlevel = LowLevel(plan)
        estimator = _estimator(plan, perception, detector, model_path, names_path)
        on_tick: list[Callable[[Tick], None]] = []
        bag_path: Path | None = None
        if record_bag:
            bag_path = out / 'flight'
            write_tick, close_bag = _bag_callback(plan, bag_path, bag_images)
            on_tick.append(write_tick)
            closers.append(close_bag)
        n_ticks = int(round(shot_s / plan.controller.dt_s + 0.4999999))
        bar = _Progress(n_ticks, progress)
        on_tick.append(bar)
        if video:
            preview = PreviewRecorder(plan, out, fps=video_fps, video=True)
        wall0 = time.monotonic()
        ticks = run(plan, sim, sim, perception=estimator, pacing='fast', on_tick=on_tick, controller=controller,
                    lowlevel=lowlevel, on_frame=preview, frame_rate_hz=video_fps if video else 0.0,
                    duration_s=shot_s, keep_frames=False)
        wall_s = time.monotonic() - wall0
        bar.close()
        bar = None
        for close in closers:
            close()
        closers.clear()
        video_path = preview.close() if preview is not None else None
        keyframes = preview.keyframes.paths if preview is not None else []
        ratio = wall_s / shot_s if shot_s > 0 else float('inf')
        note = (f'Dry-run in the built-in simulator (seed {seed}, perception {perception}): '
                f'{wall_s:.1f} s of wall time for {shot_s:.1f} s of shot (×{ratio:.2f} real time).')
        run_info = {'seed': seed, 'perception': perception, 'video': video, 'wall_s': wall_s, 'shot_s': shot_s,
                    'realtime_ratio': ratio}
        report = write_report(plan, ticks, out, video=video, preview=video_path, keyframes=keyframes, note=note,
                              run_info=run_info)
        summary = json.loads(report.summary.read_text(encoding='utf-8'))
        return DryRunResult(out, report, summary, len(ticks), shot_s, wall_s, bag_path, ticks)
    except Exception as exc:
        if not isinstance(exc, _project_errors()):
            raise
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        msg = f'dry-run of {plan.name!r} failed: {text}'
        raise DryRunError(msg) from exc
    finally:
        if bar is not None:
            bar.close()
        for close in closers:
            try:
                close()
            except Exception as exc:  # noqa: BLE001 - already failing; keep the first error
                if not isinstance(exc, _project_errors()):
                    raise
        if preview is not None:
            try:
                preview.close()
            except ReportError:
                pass
