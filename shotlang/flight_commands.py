"""``shot dry-run``, ``shot replay`` and ``shot bag``: the subcommands that run the runtime.

Each handler imports ``runtime`` inside its body, so ``shot lint`` and ``shot compile`` never
load CasADi, OpenCV or rosbags.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shotlang.cli import compile_checked, subcommand
from shotlang.expr import Num

DRY_RUN_EPILOG = """\
examples:
  shot dry-run examples/e3_dolly_zoom.yaml -o out/e3        fly the dolly zoom, report in out/e3/
  shot dry-run examples/e1_plane.yaml --perception truth    skip detection: the MPC sees true poses
  shot dry-run shot.yaml --duration 10s --no-video          a quick look at the first 10 s
  shot dry-run shot.yaml --solver fast                      the fast solver path instead of Ipopt
  shot dry-run shot.yaml --solver fast --native             ... with its functions compiled by gcc (cached)

Open DIR/report.html in a browser: metrics per sequence, plots, the preview video.

environment:
  SHOTLANG_CACHE_DIR   where --native keeps compiled solvers (default ~/.cache/shotlang/solvers)
  SHOTLANG_BLASFEO     a BLASFEO library built for this CPU, for the fast solver (see README)
"""


def _dry_run_configure(p: argparse.ArgumentParser) -> None:
    p.epilog = DRY_RUN_EPILOG
    p.add_argument('file', metavar='SCRIPT', help='shot script (YAML)')
    p.add_argument('-o', '--out', metavar='DIR', help='output folder (default: out/<shot name>)')
    p.add_argument('--seed', type=int, default=0, help='seed of the simulator noise and gusts (default 0)')
    p.add_argument('--no-video', action='store_true', help='skip preview.mp4 and the key frames (faster)')
    p.add_argument('--perception', choices=('images', 'truth'), default='images',
                   help='images: detect and track targets in the rendered RGB-D frames (default); '
                        'truth: give the MPC the simulator\'s true target poses')
    p.add_argument('--detector', choices=('sim', 'hog', 'yolo'), default='sim',
                   help='detector for --perception images (default sim: colour and shape)')
    p.add_argument('--yolo-model', metavar='PATH', help='ONNX model of the yolo detector (YOLOv5/v8 layouts)')
    p.add_argument('--yolo-names', metavar='PATH', help='class names of the yolo model, one per line')
    p.add_argument('--solver', choices=('ipopt', 'fast'),
                   help="override the script's controller.solver (fast: fatrop, 1.5-4x faster than Ipopt; a fatrop "
                        'solve that fails or outlasts 0.1 s, 0.3 s cold, is redone by Ipopt)')
    p.add_argument('--native', action='store_true',
                   help='compile the solver\'s functions to machine code with gcc: a tick 10-20%% faster, after '
                        'a compilation of up to a minute per sequence window on first use (cached in '
                        '$SHOTLANG_CACHE_DIR, default ~/.cache/shotlang/solvers)')
    p.add_argument('--duration', metavar='TIME', help='fly only the first TIME of the shot, e.g. 10s')
    p.add_argument('--no-bag', action='store_true', help='do not record the flight as a ROS 2 bag')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def _parse_duration(text: str | None) -> float | None:
    """Seconds of a time such as ``10s`` or ``1.5min``; raises ValueError with a reason."""
    if text is None:
        return None
    from shotlang.expressions import TIME, ExprError, parse_expression

    try:
        q = parse_expression(text)
    except ExprError as exc:
        raise ValueError(str(exc)) from None
    if q.dim != TIME or not isinstance(q.expr, Num):
        msg = 'must be a time with its unit, e.g. 10s'
        raise ValueError(msg)
    return q.expr.value


def _dry_run(args: argparse.Namespace) -> int:
    try:
        duration_s = _parse_duration(args.duration)
    except ValueError as exc:
        print(f'shot dry-run: error: --duration {args.duration!r}: {exc}', file=sys.stderr)
        return 1
    plan = compile_checked(args.file, hint='shot: {path}: {errors} error(s); fix them before flying '
                                            '(see `shot lint {path}`)')
    if plan is None:
        return 1
    from runtime.dryrun import DryRunError, dry_run

    out = Path(args.out) if args.out else Path('out') / plan.name
    try:
        res = dry_run(plan, out, seed=args.seed, video=not args.no_video, perception=args.perception,
                      record_bag=not args.no_bag, progress=not args.quiet, duration_s=duration_s,
                      detector=args.detector, solver=args.solver, native=args.native, model_path=args.yolo_model,
                      names_path=args.yolo_names)
    except DryRunError as exc:
        print(f'shot dry-run: error: {exc}', file=sys.stderr)
        return 1
    print(f'flew {res.shot_s:.1f} s of shot in {res.wall_s:.1f} s (x{res.realtime_ratio:.2f} real time), '
          f'{res.ticks} ticks')
    print(f'report: {res.report.html}')
    if res.bag is not None:
        print(f'bag:    {res.bag}')
    return 0


REPLAY_EPILOG = """\
examples:
  shot replay out/e3/flight                                score a dry-run's bag with the script inside it
  shot replay take.mcap examples/e3_dolly_zoom.yaml -o review   score a take against a (new) script
  shot replay take.bag shot.yaml --topic-map preset=mavros-realsense   a foreign ROS 1 flight
  shot replay out/e3/flight --rerun-mpc                    how far today's MPC departs from what was flown
"""

BAG_EPILOG = """\
examples:
  shot bag info out/e3/flight            topics, types, counts, duration, embedded script
  shot bag export out/e3/flight e3.bag   a ROS 1 copy
  shot bag recover killed.mcap fixed     salvage a recording that was killed
"""


def _replay_configure(p: argparse.ArgumentParser) -> None:
    p.epilog = REPLAY_EPILOG
    p.add_argument('bag', help='ROS 2 bag folder, .mcap or .db3, or a ROS 1 .bag')
    p.add_argument('script', nargs='?', help='shot script to score against (default: the one stored in the bag)')
    p.add_argument('-o', '--out', help='report folder (default: <bag>-replay)')
    p.add_argument('--topic-map', nargs='+', default=[], metavar='ROLE=/TOPIC',
                   help="map roles to a foreign bag's topics (odom, perception_color, perception_depth, "
                        'perception_info, cine_image, lens, ...), or preset=mavros-realsense, odom_frame=ned, '
                        'camera_pitch_deg=X')
    p.add_argument('--perception', action='store_true', help='re-run detection and tracking on the recorded frames')
    p.add_argument('--detector', default='sim', choices=('sim', 'hog', 'yolo'), help='detector for --perception')
    p.add_argument('--rerun-mpc', action='store_true', help='re-solve the MPC at every tick and report plan departure')
    p.add_argument('--video', action='store_true', help='also write preview.mp4 from the recorded cine frames')


def _replay(args: argparse.Namespace) -> int:
    from runtime.replay import main

    return main(args)


def _bag_configure(p: argparse.ArgumentParser) -> None:
    p.epilog = BAG_EPILOG
    p.add_argument('rest', nargs=argparse.REMAINDER, metavar='info BAG | export BAG OUT.bag | recover BAG [OUT]',
                   help='info: topics, types, counts, duration, embedded script; export: a ROS 1 copy; '
                        'recover: index an unclosed or truncated bag into a new one')


def _bag(args: argparse.Namespace) -> int:
    from runtime.replay import bag_main

    return bag_main(args.rest)


subcommand('dry-run', 'fly a script in the built-in simulator and write a report', _dry_run_configure, _dry_run,
           'Fly the whole script closed loop in the built-in simulator (MPC, Ruckig low level, perception) and '
           'write DIR/report.html, summary.json, preview.mp4, key frames and a ROS 2 bag of the flight.')
subcommand('replay', 'score a recorded flight (ROS 1 or ROS 2 bag) against a script', _replay_configure, _replay,
           'Score a recorded flight against a script (by default the one stored in the bag): the same report and '
           'summary.json as a dry-run.')
subcommand('bag', 'inspect, export or recover a flight bag', _bag_configure, _bag,
           'shot bag info BAG | shot bag export BAG OUT.bag | shot bag recover BAG [OUT]')
