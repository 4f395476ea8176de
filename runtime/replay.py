"""``shot replay``: score a recorded flight (ours or a foreign bag) against a script.

The bag is read back as Ticks (:func:`runtime.bag.read_flight`), completed from the plan where
a foreign bag lacks something (sequence names, a fixed lens), optionally re-perceived
(``perception``) and re-planned (``rerun_mpc``), then scored by the same report code as a
dry-run (:func:`runtime.report.write_report`).  Damage is reported, never raised as a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from runtime.bag import BagError, Flight, TopicMap, read_flight
from runtime.state import TargetPrediction
from runtime.tick import Tick
from shotlang.plan import Plan


class ReplayError(Exception):
    """A replay that cannot run at all (no plan, nothing readable): the message says what and where."""


@dataclass
class ReplayResult:
    """What a replay produced: the rebuilt ticks, the summary and what was wrong with the bag."""

    plan: Plan
    ticks: list[Tick]
    summary: dict[str, Any] | None
    problems: list[str]
    skipped_messages: int
    skipped_bytes: int
    #: Shot time covered by the ticks (s) and wall time the replay took (s).
    shot_s: float
    wall_s: float
    out_dir: Path | None = None
    rerun_mpc: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def realtime_factor(self) -> float:
        """Shot time replayed per second of wall time (×real time)."""
        return self.shot_s / self.wall_s if self.wall_s > 0 else math.inf


def compile_script_file(path: str | Path) -> Plan:
    """The Plan of the shot script at ``path`` (ReplayError with the compiler's first error)."""
    from shotlang.compile import compile as compile_script
    from shotlang.errors import ShotError
    from shotlang.load import load

    try:
        return compile_script(load(path))
    except ShotError as err:
        msg = f'{path}: {err}'
        raise ReplayError(msg) from None
    except OSError as err:
        msg = f'{path}: cannot read script: {err.strerror}'
        raise ReplayError(msg) from None


def _plan_of(plan: Plan | None, flight: Flight) -> Plan:
    if plan is not None:
        return plan
    if not flight.plan_json:
        msg = f'{flight.path}: no plan stored in the bag (/shot/plan); give the SCRIPT to score it against'
        raise ReplayError(msg)
    try:
        return Plan.from_json(flight.plan_json)
    except (ValueError, KeyError, TypeError) as err:
        msg = f'{flight.path}: stored plan /shot/plan is unreadable ({err}); give the SCRIPT'
        raise ReplayError(msg) from None


def _complete(plan: Plan, ticks: list[Tick], relabel: bool = False) -> list[Tick]:
    """Fill what a foreign bag lacks: the sequence name from plan time, a fixed lens at the plan's start values.

    ``relabel`` names every tick's sequence from the plan (scoring against a script other than the flown one).
    """
    cam = plan.camera
    out = []
    for tk in ticks:
        v = tk.vehicle
        if math.isnan(v.focal_length_m):
            v = replace(v, focal_length_m=cam.focal_length_m.initial, focus_distance_m=cam.focus_distance_m.initial,
                        aperture_fnum=cam.aperture_fnum.initial)
        seg = tk.segment if tk.segment and not relabel else (plan.segment_at(tk.t_s).name if plan.segments else '')
        if v is not tk.vehicle or seg != tk.segment:
            tk = replace(tk, vehicle=v, segment=seg)
        out.append(tk)
    return out


def _reperceive(plan: Plan, ticks: list[Tick], flight: Flight, detector: str, problems: list[str]) -> list[Tick]:
    """Run detection and tracking again on the recorded perception frames, decoding one at a time."""
    from runtime.perception import Tracker, make_detector

    det = make_detector(detector, plan)
    tracker = Tracker(plan)
    out = []
    used = 0
    for i, tk in enumerate(ticks):
        frame = flight.frame(i, 'perception')
        if frame is None or frame.depth_m is None:
            out.append(replace(tk, targets_est=()))
            continue
        dets = tuple(det.detect(frame))
        update = tracker.update(tk.t_s, frame, dets)
        out.append(replace(tk, targets_est=tuple(update.estimates), detections=dets))
        used += 1
    if used == 0:
        problems.append('--perception: the bag has no perception colour + depth frames; estimates are empty')
    return out


def _rerun_mpc(plan: Plan, ticks: list[Tick]) -> dict[str, Any]:
    """Re-solve the MPC at every tick from the recorded state; how far each plan departs from what was flown."""
    from runtime.mpc import Controller

    ctrl = Controller(plan)
    dt, n = plan.controller.dt_s, plan.controller.horizon_steps
    t_flown = np.array([tk.t_s for tk in ticks])
    p_flown = np.array([tk.vehicle.p_world for tk in ticks])
    flown_dev: list[float] = []
    next_dev: list[float] = []
    plan_dev: list[float] = []
    times: list[float] = []
    statuses: dict[str, int] = {}
    for tk in ticks:
        targets = tk.targets_est or tk.targets_true
        preds = {t.name: TargetPrediction.constant_velocity(t, dt, n) for t in targets}
        if len(preds) < len(plan.targets):
            statuses['no_targets'] = statuses.get('no_targets', 0) + 1
            continue
        res = ctrl.step(tk.t_s, tk.vehicle, preds)
        status = 'fallback' if res.fallback else res.status.name.lower()
        statuses[status] = statuses.get(status, 0) + 1
        times.append(res.solve_time_s)
        t_h = tk.t_s + dt * np.arange(n + 1)
        inside = t_h <= t_flown[-1] + 1e-9
        if inside.any():
            flown = np.stack([np.interp(t_h[inside], t_flown, p_flown[:, i]) for i in range(3)], axis=1)
            gaps = np.linalg.norm(res.p_world[inside] - flown, axis=1)
            flown_dev.append(float(np.max(gaps)))
            if len(gaps) > 1:
                next_dev.append(float(gaps[1]))
        if tk.solve is not None and len(tk.solve.p_world_plan) == n + 1:
            plan_dev.append(float(np.max(np.linalg.norm(res.p_world - tk.solve.p_world_plan, axis=1))))

    def stats(values: list[float]) -> dict[str, float | None]:
        return ({'mean': float(np.mean(values)), 'max': float(np.max(values))} if values
                else {'mean': None, 'max': None})

    # Over the horizon (max per tick), and at the next tick only: what the vehicle was asked to do next.
    return {'ticks': len(ticks), 'status': statuses, 'departure_from_flown_m': stats(flown_dev),
            'departure_from_flown_next_step_m': stats(next_dev),
            'departure_from_recorded_plan_m': stats(plan_dev), 'solve_time_s': stats(times)}


def replay(bag_path: str | Path, plan: Plan | str | Path | None = None, out_dir: str | Path | None = None,
           topic_map: TopicMap | Sequence[str] | None = None, perception: bool = False, rerun_mpc: bool = False,
           video: bool = False, detector: str = 'sim', report: bool = True) -> ReplayResult:
    """Replay the flight in ``bag_path`` against ``plan`` (a Plan, a script path, or None: the bag's own).

    Writes report.html and summary.json into ``out_dir`` when given (``report`` False only
    computes the summary).  Raises :class:`ReplayError` only when nothing can be scored.
    """
    wall0 = time.perf_counter()
    try:
        tmap = topic_map if isinstance(topic_map, TopicMap) or topic_map is None else TopicMap.parse(topic_map)
    except BagError as err:
        raise ReplayError(str(err)) from None
    # The report draws key frames from the cine images; perception needs its own camera's.
    want_frames = {'cine'} if out_dir is not None and report else set()
    if perception:
        want_frames.add('perception')
    given = plan if isinstance(plan, Plan) or plan is None else compile_script_file(plan)
    try:
        # A foreign bag has no tick clock of its own: ticks follow the plan's ΔT.
        cam = given.camera if given is not None else None
        lens = (cam.focal_length_m.initial, cam.focus_distance_m.initial, cam.aperture_fnum.initial) if cam else None
        flight = read_flight(bag_path, tmap, dt_s=given.controller.dt_s if given is not None else None,
                             frames=want_frames, initial_lens=lens, lazy_frames=True)
    except BagError as err:
        raise ReplayError(str(err)) from None
    the_plan = _plan_of(given, flight)
    problems = flight.problems  # the same list: frames decoded later add their lines to it
    ticks = _complete(the_plan, flight.ticks, relabel=given is not None)
    if not ticks:
        msg = f'{bag_path}: nothing to replay: ' + ('; '.join(problems) if problems else 'no ticks')
        raise ReplayError(msg)
    if perception:
        from runtime.perception import PerceptionError

        try:
            ticks = _reperceive(the_plan, ticks, flight, detector, problems)
        except PerceptionError as err:
            msg = f'--perception on {bag_path}: {err}'
            raise ReplayError(msg) from None
    rerun = None
    if rerun_mpc:
        from runtime.mpc.errors import MpcError

        try:
            rerun = _rerun_mpc(the_plan, ticks)
        except MpcError as err:
            msg = f'--rerun-mpc on {bag_path}: {err}'
            raise ReplayError(msg) from None
    shot_s = ticks[-1].t_s - ticks[0].t_s + the_plan.controller.dt_s
    run_info: dict[str, Any] = {'source': 'replay', 'bag': str(bag_path), 'ticks': len(ticks),
                                'problems': problems, 'skipped_messages': flight.skipped_messages,
                                'skipped_bytes': flight.skipped_bytes, 'perception': perception}
    if rerun is not None:
        run_info['rerun_mpc'] = rerun
    summary: dict[str, Any] | None
    if out_dir is not None and report:
        from runtime.report import ReportError, write_report

        try:
            video_path, keyframes = _preview(the_plan, ticks, flight, Path(out_dir), video)
            paths = write_report(the_plan, ticks, out_dir, video=video, preview=video_path, keyframes=keyframes,
                                 note=_note(bag_path, problems), run_info=run_info)
        except ReportError as err:
            msg = f'{bag_path}: report failed: {err}'
            raise ReplayError(msg) from None
        summary = json.loads(Path(paths.summary).read_text(encoding='utf-8'))
    else:
        from runtime.report.metrics import summarize

        summary = summarize(the_plan, ticks)
        summary['run'] = run_info
        if out_dir is not None:
            Path(out_dir).mkdir(parents=True, exist_ok=True)
            (Path(out_dir) / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n', encoding='utf-8')
    wall_s = time.perf_counter() - wall0
    return ReplayResult(the_plan, ticks, summary, problems, flight.skipped_messages, flight.skipped_bytes, shot_s,
                        wall_s, Path(out_dir) if out_dir is not None else None, rerun)


def _preview(plan: Plan, ticks: list[Tick], flight: Flight, out_dir: Path,
             video: bool) -> tuple[Path | None, list[tuple[str, float, Path]]]:
    """Preview video and key frames from the recorded cine frames, decoded one at a time."""
    from runtime.report import ReportError
    from runtime.report.video import KeyFrames, PreviewRecorder, ViewAt

    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        msg = f'cannot create report folder {str(out_dir)!r}: {exc.strerror}'
        raise ReportError(msg) from None
    rec = PreviewRecorder(plan, out_dir, fps=1.0 / plan.controller.dt_s, video=video)
    # Without a video only the key frames need a frame: the first one at or after each key-frame time.
    due = sorted(s.t0_s + f * s.duration_s for s in plan.segments for f in KeyFrames.FRACTIONS)
    for i, tk in enumerate(ticks):
        if not video:
            if not due or tk.t_s + 1e-9 < due[0]:
                continue
        frame = flight.frame(i, 'cine')
        if frame is not None:
            rec(ViewAt(tk.t_s, tk.segment, frame, tk.vehicle, tk.targets_true or tk.targets_est))
            while due and tk.t_s + 1e-9 >= due[0]:
                due.pop(0)
    return rec.close(), list(rec.keyframes.paths)


def _note(bag_path: str | Path, problems: Sequence[str]) -> str:
    text = f'Replay of {bag_path}.'
    if problems:
        text += ' Problems: ' + ' | '.join(problems)
    return text


def main(args: argparse.Namespace) -> int:
    """``shot replay`` (its arguments are parsed by ``shotlang.cli``): 0 on success, 1 with one line on stderr."""
    out = args.out or f'{Path(args.bag).name}-replay'
    try:
        tmap = TopicMap.parse(args.topic_map)
        res = replay(args.bag, args.script, out, tmap, perception=args.perception, rerun_mpc=args.rerun_mpc,
                     video=args.video, detector=args.detector)
    except (ReplayError, BagError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    for line in res.problems:
        print(f'warning: {line}', file=sys.stderr)
    print(f'replayed {len(res.ticks)} ticks ({res.shot_s:.1f} s of shot in {res.wall_s:.1f} s, '
          f'×{res.realtime_factor:.1f} real time) -> {out}')
    if res.rerun_mpc is not None:
        dep = res.rerun_mpc['departure_from_flown_m']
        nxt, rec = res.rerun_mpc['departure_from_flown_next_step_m'], res.rerun_mpc['departure_from_recorded_plan_m']
        if dep['max'] is not None:
            print(f're-solved MPC vs flown path: {nxt["mean"]:.3f} m at the next tick, {dep["mean"]:.3f} m over the '
                  f'horizon on average ({dep["max"]:.3f} m at most)')
        if rec['max'] is not None:
            print(f're-solved MPC vs recorded plans: {rec["mean"]:.3f} m on average, {rec["max"]:.3f} m at most')
    return 0


def bag_main(argv: Sequence[str] | None = None) -> int:
    """``shot bag info BAG`` and ``shot bag export BAG OUT.bag`` (ROS 1) and ``shot bag recover BAG``."""
    from runtime.bag import bag_info, export_ros1, recover

    p = argparse.ArgumentParser(prog='shot bag', description='Inspect, export or recover flight bags.')
    sub = p.add_subparsers(dest='cmd', required=True)
    sub.add_parser('info', help='topics, types, counts, duration, embedded script').add_argument('bag')
    exp = sub.add_parser('export', help='write a ROS 1 .bag copy')
    exp.add_argument('bag')
    exp.add_argument('out')
    rec = sub.add_parser('recover', help='index an unclosed or truncated bag into a new one')
    rec.add_argument('bag')
    rec.add_argument('out', nargs='?')
    args = p.parse_args(argv)
    try:
        if args.cmd == 'info':
            print(bag_info(args.bag), end='')
        elif args.cmd == 'export':
            print(export_ros1(args.bag, args.out))
        else:
            r = recover(args.bag, args.out)
            print(f'{r.path}: {r.messages} messages recovered, {r.bytes_skipped} of {r.bytes_total} bytes unusable'
                  + (f' ({r.reason})' if r.reason else ''))
    except BagError as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    return 0


__all__ = ['ReplayError', 'ReplayResult', 'bag_main', 'compile_script_file', 'main', 'replay']
