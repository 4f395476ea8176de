"""MPC speed benchmark: per-tick solve time, iterations and failures of both solver paths, as JSON.

Each scenario runs one closed loop driven by the Ipopt plan (the plant applies the first
planned state, i.e. the MPC's own model with perfect knowledge of the targets); at every tick
the fast path, and the fast path with native code (``runtime.mpc.native``), solve the *same*
problem (same state, same predictions, each its own warm start), so every path is timed on
identical ticks in the same run and their optima can be compared.  The first run compiles the
native solvers (about a minute, progress on stderr); later runs load them from the cache.

Run: ``OMP_NUM_THREADS=1 python -m benchmarks.mpc [--ticks 240] [--no-native] [--blasfeo LIB]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import casadi
import numpy as np

from runtime.mpc import Controller, MpcResult, SolveStatus
from runtime.mpc.blasfeo import BLASFEO_ENV, loaded_blasfeo
from runtime.state import TargetPrediction, TargetState, VehicleState, camera_rotation, yaw_rotation
from shotlang.expr import Binary, Distance, Num
from shotlang.plan import (
    ConstantVelocity,
    ControllerSettings,
    FocalLengthTerm,
    FocusTerm,
    FrameTerm,
    Motion,
    ObstacleSpec,
    Plan,
    SceneSpec,
    Segment,
    Static,
    ViewTerm,
)
from tests.plans import MM, cowboy_shot_plan, dolly_zoom_plan, person


def target_state(plan: Plan, name: str, t_s: float) -> TargetState:
    """Ground truth of a static or constant-velocity target at plan time ``t_s``."""
    motion = plan.scene.motions[name]
    R = yaw_rotation(plan.target(name).heading_rad)
    if isinstance(motion, Static):
        return TargetState(name, np.array(motion.position_world, float), np.zeros(3), R)
    if isinstance(motion, ConstantVelocity):
        v = np.array(motion.velocity_world, float)
        return TargetState(name, np.array(motion.start_world, float) + t_s * v, v, R)
    msg = f'benchmark scenes support static and constant-velocity targets, not {motion.kind!r}'
    raise ValueError(msg)


def predictions(plan: Plan, t_s: float) -> dict[str, TargetPrediction]:
    """Perfect-knowledge predictions of every target over the horizon."""
    c = plan.controller
    return {t.name: TargetPrediction.constant_velocity(target_state(plan, t.name, t_s), c.dt_s, c.horizon_steps)
            for t in plan.targets}


def start_vehicle(plan: Plan) -> VehicleState:
    """The vehicle at rest at the plan's start pose with the lens at its initial values."""
    d, cam = plan.drone, plan.camera
    return VehicleState(0.0, np.array(d.start_position_world, float), np.zeros(3),
                        camera_rotation(d.start_yaw_rad, d.start_pitch_rad), cam.focal_length_m.initial,
                        cam.focus_distance_m.initial, cam.aperture_fnum.initial)


@dataclass
class Loop:
    """What a closed loop recorded, tick by tick."""

    results: list[MpcResult] = field(default_factory=list)
    vehicles: list[VehicleState] = field(default_factory=list)
    #: Wall time (s) of each ``Controller.step``, solve included.
    step_s: list[float] = field(default_factory=list)
    #: The same of each shadow controller, by name.
    shadow: dict[str, list[MpcResult]] = field(default_factory=dict)
    shadow_step_s: dict[str, list[float]] = field(default_factory=dict)


def closed_loop(plan: Plan, ticks: int, vehicle: VehicleState | None = None, solver: str | None = None,
                shadows: dict[str, Controller] | None = None,
                on_tick: Callable[[MpcResult], None] | None = None) -> Loop:
    """Run ``ticks`` MPC ticks; the plant moves to the first planned state (the MPC's own model).

    Each of ``shadows`` solves the same tick without driving the plant, in an order that rotates
    from tick to tick.
    """
    ctrl = Controller(plan, solver=solver)
    shadows = shadows or {}
    veh = vehicle if vehicle is not None else start_vehicle(plan)
    loop = Loop(shadow={name: [] for name in shadows}, shadow_step_s={name: [] for name in shadows})
    names = list(shadows)
    t = 0.0
    for tick in range(ticks):
        pred = predictions(plan, t)
        t0 = time.perf_counter()
        res = ctrl.step(t, veh, pred)
        loop.step_s.append(time.perf_counter() - t0)
        for i in range(len(names)):
            name = names[(tick + i) % len(names)]
            t0 = time.perf_counter()
            loop.shadow[name].append(shadows[name].step(t, veh, pred))
            loop.shadow_step_s[name].append(time.perf_counter() - t0)
        loop.results.append(res)
        loop.vehicles.append(veh)
        if on_tick is not None:
            on_tick(res)
        t += plan.controller.dt_s
        veh = replace(res.state_at(1), t_s=t)
    loop.vehicles.append(veh)
    return loop


def with_controller(plan: Plan, horizon: int, solver: str) -> Plan:
    """The plan with another horizon and solver."""
    return replace(plan, controller=replace(plan.controller, horizon_steps=horizon, solver=solver))  # type: ignore[arg-type]


def one_target_plan(horizon: int = 5, solver: str = 'ipopt') -> Plan:
    """E3, the paper's dolly zoom: cowboy shot 12 s, then 35 → 450 mm over 60 s, one cactus."""
    return dolly_zoom_plan(solver=solver, horizon=horizon)


def three_target_plan(horizon: int = 5, solver: str = 'ipopt', duration_s: float = 75.0) -> Plan:
    """Three people walking north side by side, the middle one framed from the front, past two cacti (E4-like).

    The three targets are kept mutually unoccluded (eq. occ) and every target and obstacle at
    d_min (eq. collisionConstraints).
    """
    base = cowboy_shot_plan(solver=solver, horizon=horizon)
    names = ('actor', 'left', 'right')
    people = tuple(person(n, heading_rad=math.pi / 2) for n in names)
    obstacles = (ObstacleSpec('cactus-1', 'cactus', (2.2, 22.0, 0.0), 2.5, 0.4),
                 ObstacleSpec('cactus-2', 'cactus', (-3.0, 34.0, 0.0), 2.5, 0.4))
    seg = Segment(
        name='walk',
        t0_s=0.0,
        t1_s=duration_s,
        frame=(FrameTerm('actor', 'nose', Num(480.0), Num(180.0), 0.5, 1.0),
               FrameTerm('actor', 'hips', Num(480.0), Num(360.0), 0.5, 1.0)),
        focus=FocusTerm(Binary('-', Distance('actor'), Num(3.0)), None, 10.0, 0.0),
        focal_length=FocalLengthTerm(Num(35 * MM), 10.0),
        view=(ViewTerm('actor', Num(0.0), Num(0.0), None, 500.0, 0.0),),
        avoid_occlusion=names,
        avoid_collision=names + tuple(o.name for o in obstacles),
    )
    walk = (0.0, 0.5, 0.0)
    motions: dict[str, Motion] = {
        'actor': ConstantVelocity((0.0, 0.0, 0.9), walk),
        'left': ConstantVelocity((-1.6, -0.6, 0.9), walk),
        'right': ConstantVelocity((1.7, -0.4, 0.9), walk),
    }
    drone = replace(base.drone, start_position_world=(2.0, 9.0, 1.8), start_yaw_rad=math.atan2(-9.0, -2.0))
    return replace(
        base,
        name='three-targets',
        drone=drone,
        controller=ControllerSettings(dt_s=0.3, horizon_steps=horizon, solver=solver),  # type: ignore[arg-type]
        targets=people,
        obstacles=obstacles,
        scene=SceneSpec(motions=motions, ground='desert'),
        segments=(seg,),
    )


def _stats(results: list[MpcResult], step_s: list[float]) -> dict[str, float | int]:
    ms = np.array([r.solve_time_s for r in results]) * 1e3
    in_solver_ms = np.array([r.solver_time_s for r in results]) * 1e3
    it = np.array([r.iterations for r in results])
    failures = sum(1 for r in results if r.fallback or r.status is not SolveStatus.SUCCESS)
    return {
        'ticks': len(results),
        'p50_ms': round(float(np.percentile(ms, 50)), 3),
        'p90_ms': round(float(np.percentile(ms, 90)), 3),
        'p99_ms': round(float(np.percentile(ms, 99)), 3),
        'max_ms': round(float(ms.max()), 3),
        # The times above are what the controller waits; these leave out the hop to a worker process.
        'in_solver_p50_ms': round(float(np.percentile(in_solver_ms, 50)), 3),
        'in_solver_p99_ms': round(float(np.percentile(in_solver_ms, 99)), 3),
        # The whole Controller.step: parameters, bounds and initial guess, the solve, the checks.
        'step_p50_ms': round(float(np.percentile(np.array(step_s) * 1e3, 50)), 3),
        'iterations_mean': round(float(it.mean()), 2),
        'iterations_max': int(it.max()),
        'failures': failures,
    }


def objective_gap(a: MpcResult, b: MpcResult, floor: float = 0.05) -> float:
    """|J_a − J_b| / max(J_a, floor): relative disagreement of two optima (paper cost units)."""
    return abs(a.objective - b.objective) / max(abs(a.objective), floor)


def _ratios(a: dict[str, Any], b: dict[str, Any]) -> dict[str, float]:
    """a / b of the time percentiles of two ``_stats``."""
    return {k: round(a[k] / b[k], 3) for k in ('p50_ms', 'p90_ms', 'p99_ms', 'max_ms')}


def run(ticks: int, native: bool = True) -> dict[str, Any]:
    """Both paths on both scenarios at N = 5 and 20; with ``native`` the fast path compiled too."""
    load_before = os.getloadavg()[0]
    log = (lambda line: print(line, file=sys.stderr)) if native else None
    rows = []
    for scenario, build in (('1-target', one_target_plan), ('3-targets', three_target_plan)):
        for N in (5, 20):
            plan = build(horizon=N, solver='ipopt')
            shadows = {'fast': Controller(plan, solver='fast')}
            if native:
                shadows['fast_native'] = Controller(plan, solver='fast', native=True, log=log)
            loop = closed_loop(plan, ticks, solver='ipopt', shadows=shadows)
            ip = _stats(loop.results, loop.step_s)
            row: dict[str, Any] = {'scenario': scenario, 'N': N, 'ipopt': ip}
            for name, results in loop.shadow.items():
                st = _stats(results, loop.shadow_step_s[name])
                st['rescued_by_ipopt'] = sum(1 for r in results if r.solved_by == 'ipopt')
                gaps = [objective_gap(a, b) for a, b in zip(loop.results, results, strict=True)]
                st['objective_gap_max'] = round(max(gaps), 5)
                st['objective_gap_p99'] = round(float(np.percentile(gaps, 99)), 5)
                row[name] = st
                row[f'{name}_over_ipopt'] = _ratios(st, ip)
            if native:
                fa, fn = loop.shadow['fast'], loop.shadow['fast_native']
                row['fast_native_over_fast'] = _ratios(row['fast_native'], row['fast'])
                row['fast_native_gap_to_fast_max'] = round(max(objective_gap(a, b) for a, b in zip(fa, fn, strict=True)), 6)
            rows.append(row)
    return {'threads': os.environ.get('OMP_NUM_THREADS', 'unset'), 'casadi': getattr(casadi, '__version__', 'unknown'),
            'blasfeo': loaded_blasfeo(), 'load_average_1min': [round(load_before, 2), round(os.getloadavg()[0], 2)], 'dt_s': 0.3, 'rows': rows}


def with_tuned_blasfeo(result: dict[str, Any], library: str, ticks: int, native: bool) -> dict[str, Any]:
    """``result`` with each row's fast paths measured again in a child process on ``library``.

    Which BLASFEO fatrop uses is fixed per process (``runtime.mpc.blasfeo``), so the other one
    runs right after this one, on the same (deterministic) ticks.
    """
    cmd = [sys.executable, '-m', 'benchmarks.mpc', '--ticks', str(ticks)] + ([] if native else ['--no-native'])
    done = subprocess.run(cmd, env={**os.environ, BLASFEO_ENV: library}, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        msg = f'the run on {library} failed: {(done.stderr.strip().splitlines() or ["no message"])[-1]}'
        raise SystemExit(msg)
    tuned = json.loads(done.stdout)
    result['tuned_blasfeo'] = tuned['blasfeo']
    for row, other in zip(result['rows'], tuned['rows'], strict=True):
        for name in [n for n in ('fast', 'fast_native') if n in row]:
            row[f'{name}_tuned_blasfeo'] = other[name]
            row[f'{name}_tuned_over_generic'] = _ratios(other[name], row[name])
    return result


def main(argv: list[str] | None = None) -> int:
    """Print the benchmark JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--ticks', type=int, default=240, help='closed-loop ticks per case (default 240)')
    parser.add_argument('--no-native', action='store_true',
                        help='leave out the fast path with native code (compiled with gcc on the first run, ~1 min)')
    parser.add_argument('--blasfeo', metavar='LIB',
                        help='also measure the fast paths on this BLASFEO library (a second process, see '
                             'runtime/mpc/blasfeo.py)')
    args = parser.parse_args(argv)
    if args.blasfeo and os.environ.get(BLASFEO_ENV):
        parser.error(f'--blasfeo compares against CasADi\'s BLASFEO: unset {BLASFEO_ENV} first')
    result = run(args.ticks, native=not args.no_native)
    if args.blasfeo:
        result = with_tuned_blasfeo(result, args.blasfeo, args.ticks, native=not args.no_native)
    json.dump(result, sys.stdout, indent=1)
    sys.stdout.write('\n')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
