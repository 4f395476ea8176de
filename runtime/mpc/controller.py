"""The CineMPC controller: one solve per tick over the plan, warm-started, with a safe fallback.

Per tick: the segment window of the horizon's first step picks the prebuilt problem; the
per-step masks, target predictions and occlusion rule fill its parameters; the previous
solution shifted by the elapsed steps is the initial guess.  A returned point is used only
when it is finite and satisfies every constraint to :data:`FEASIBILITY_TOL`; a failed warm
solve is retried once with the cold-start settings (within half the CPU budget); otherwise the
previous solution's inputs are replayed from the current state (then braking), or, with no
usable previous solution, the drone brakes to rest with gimbal and lens still.

Occlusion rule (paper eq. occ2): for each pair whose boxes overlap vertically at k_0, the
one fully left of the other stays left.  Once ordered, a pair keeps its order while the boxes
stay side by side, even when they are briefly vertically apart (the drone passing over or under
one of them); boxes within :data:`OCCLUSION_TOUCH_PX` count as side by side, since the previous
tick holds them exactly touching.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from runtime import optics
from runtime.mpc import dynamics as dyn
from runtime.mpc.blasfeo import load_configured
from runtime.mpc.errors import MpcError
from runtime.mpc.native import native_nlpsols
from runtime.mpc.problem import Problem, bounds, build_problem, occluders, occlusion_pairs
from runtime.mpc.result import COST_TERMS, MpcResult, SolveStatus
from runtime.mpc.solvers import SOLVERS, SolveOutput, SolverPath, warm_recipe
from runtime.state import TargetPrediction, VehicleState
from shotlang.plan import Plan

#: Largest constraint violation accepted in a returned solution (scaled constraint units).
FEASIBILITY_TOL = 1e-4
#: A measured state this far (m) on the wrong side of a collision bound relaxes it.
RELAX_TRIGGER_M = 1e-3
#: Slack (m) of a relaxed geofence bound, beyond what braking at once reaches: a bound met only by
#: full braking leaves the solver a feasible set of one point (Ipopt ran out of iterations there), and
#: the terminal rows' smooth maximum adds up to 2 mm to their braking margin.
FENCE_SLACK_M = 0.01
#: Boxes closer than this (px) still count as side by side when the occlusion rule is chosen.
OCCLUSION_TOUCH_PX = 2.0


class Controller:
    """Builds the NLPs of a plan once, then solves one per tick (``step``)."""

    def __init__(self, plan: Plan, solver: str | None = None, native: bool = False,
                 log: Callable[[str], None] | None = None) -> None:
        """Build one parametrised problem and solver per window of segments a horizon can span.

        ``native``: the warm-start solver runs the NLP's functions as machine code, compiled with
        gcc on first use and cached (``runtime.mpc.native``; ``log`` hears about compilations).
        """
        if not plan.segments:
            msg = f'plan {plan.name!r} has no segments'
            raise MpcError(msg)
        self.plan = plan
        self.solver = solver if solver is not None else plan.controller.solver
        if self.solver not in SOLVERS:
            msg = f'unknown solver {self.solver!r}, expected one of {SOLVERS!r}'
            raise MpcError(msg)
        if self.solver == 'fast':
            load_configured()  # $SHOTLANG_BLASFEO, before fatrop's plugin loads
        self.N = plan.controller.horizon_steps
        self.dt = plan.controller.dt_s
        if self.N < 1 or self.dt <= 0:
            msg = f'controller needs horizon_steps >= 1 and dt_s > 0, got {self.N!r} and {self.dt!r}'
            raise MpcError(msg)
        self._occluders = occluders(plan)
        self._pairs = occlusion_pairs(plan)
        _, _, self._lbu, self._ubu = bounds(plan)
        self._window_of: dict[int, tuple[int, ...]] = {}
        self._problems: dict[tuple[int, ...], Problem] = {}
        self._paths: dict[tuple[int, ...], SolverPath] = {}
        last = len(plan.segments) - 1
        for i, seg in enumerate(plan.segments):
            j = last if i == last else plan.segment_index_at(seg.t1_s + self.N * self.dt)
            window = tuple(range(i, max(i, j) + 1))
            self._window_of[i] = window
            if window not in self._problems:
                self._problems[window] = build_problem(plan, window)
        cpu_s = plan.controller.max_cpu_time_s
        warm: list[Any] = [None] * len(self._problems)
        if native:
            warm = native_nlpsols([warm_recipe(pb, self.solver, cpu_s) for pb in self._problems.values()], log=log)
        for (window, problem), fn in zip(self._problems.items(), warm, strict=True):
            self._paths[window] = SolverPath(problem, self.solver, cpu_s, warm_nlpsol=fn)
        self._prev: tuple[float, np.ndarray, np.ndarray] | None = None
        self._occ_memory: dict[int, int] = {}
        self._prev_fallback = False

    def reset(self) -> None:
        """Forget the previous solution and occlusion ordering (the next tick starts cold)."""
        self._prev = None
        self._occ_memory = {}
        self._prev_fallback = False

    def step(self, t_s: float, vehicle: VehicleState, predictions: Mapping[str, TargetPrediction]) -> MpcResult:
        """The optimal N-step plan from ``vehicle`` at plan time ``t_s`` (or a fallback, never NaN)."""
        plan, N, dt = self.plan, self.N, self.dt
        x_init = dyn.pack_state(vehicle.p_world, vehicle.v_world, vehicle.R_wc, vehicle.focal_length_m,
                                vehicle.focus_distance_m, vehicle.aperture_fnum)
        if not np.all(np.isfinite(x_init)):
            msg = f'vehicle state at t={t_s!r} s is not finite: {x_init!r}'
            raise MpcError(msg)
        t_steps = np.asarray(t_s + dt * np.arange(N + 1), dtype=np.float64)
        seg_idx = [plan.segment_index_at(float(t)) for t in t_steps]
        window = self._window_of[seg_idx[0]]
        problem, path = self._problems[window], self._paths[window]
        path.prepare()
        masks = np.zeros((N + 1, len(window)))
        for k, s in enumerate(seg_idx):
            masks[k, s - window[0]] = 1.0
        target_p, target_R = self._target_params(predictions)
        occ = self._occlusion_coefficients(x_init, target_p[0], target_R[0], seg_idx)
        params = problem.pack_params(x_init, t_steps, masks, target_p, target_R, occ)

        lbg, lbw, ubw = self._relaxed_bounds(problem, x_init, target_p)
        X0, U0 = self._initial_guess(t_s, x_init)
        w0 = problem.pack_w(X0, U0)
        warm = self._prev is not None and not self._prev_fallback
        out = path.solve(w0, params, lbg, lbw, ubw, warm=warm)
        ok, X, U, report = self._accept(problem, out, params, x_init, lbg, lbw, ubw)
        iterations, solve_time, solver_time = out.iterations, out.wall_time_s, out.solver_time_s
        if not ok and warm and solve_time < 0.5 * self.plan.controller.max_cpu_time_s:
            # The warm-start settings keep the barrier small; a hard tick may need the default ones
            # (retried only while the tick's time budget allows).
            out = path.solve(w0, params, lbg, lbw, ubw, warm=False)
            ok, X, U, report = self._accept(problem, out, params, x_init, lbg, lbw, ubw)
            iterations, solve_time = iterations + out.iterations, solve_time + out.wall_time_s
            solver_time += out.solver_time_s
        w = out.w
        if ok:
            costs_dm, objective_dm, _ = report
        fallback = not ok
        if fallback:
            X, U = self._fallback_plan(t_s, x_init)
            w = problem.pack_w(X, U)
            costs_dm, objective_dm, _ = problem.report(w, params)
        self._prev = (t_s, X, U)
        self._prev_fallback = fallback
        objective = float(objective_dm)
        costs = np.asarray(costs_dm, float)
        if not np.all(np.isfinite(costs)):
            costs = np.where(np.isfinite(costs), costs, 0.0)
        return MpcResult(
            status=out.status,
            fallback=fallback,
            t_s=t_steps,
            p_world=X[:, dyn.P].copy(),
            v_world=X[:, dyn.V].copy(),
            R_wc=np.stack([dyn.rotation_of(x) for x in X]),
            focal_length_m=X[:, dyn.FOCAL].copy(),
            focus_distance_m=X[:, dyn.FOCUS].copy(),
            aperture_fnum=X[:, dyn.APERTURE].copy(),
            acceleration_world=U[:, dyn.ACC].copy(),
            omega_body=U[:, dyn.OMEGA].copy(),
            intrinsic_rates=U[:, dyn.RATES].copy(),
            cost_terms={key: costs[:, i].copy() for i, key in enumerate(COST_TERMS)},
            iterations=iterations,
            solve_time_s=solve_time,
            solver_time_s=solver_time,
            objective=objective if np.isfinite(objective) else float('inf'),
            solver_message=out.message,
            solved_by='' if fallback else out.solved_by,
            segments=tuple(plan.segments[s].name for s in seg_idx),
        )

    def _relaxed_bounds(self, problem: Problem, x_init: np.ndarray,
                        target_p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lbg, lbw, ubw) with the collision and geofence bounds of the first steps made reachable.

        A drone measured inside d_min or outside the geofence (a tracking error, a target stepping
        closer), or too fast towards a face of the geofence to stop before it, would make the
        problem infeasible and the fallback would hold it there.  Each such bound at step k asks
        only for what is reachable: the current distance, less the approach at the current speed
        over k steps, plus ½ a_max (kΔT)² won by accelerating straight away from it (until v_max),
        never more than the bound itself.
        """
        lbg = problem.lbg.copy()
        lbw, ubw = problem.bounds_with_initial_state(x_init)
        p0, v0 = x_init[dyn.P], x_init[dyn.V]
        a_max, v_max = self.plan.drone.acceleration_max_m_s2, self.plan.drone.velocity_max_m_s

        def reach(distance: float, closing: float, k: int) -> float:
            # Full acceleration away from the bound for k steps (exact for the ZOH model), until
            # the speed away from it reaches v_max.
            t = k * self.dt
            t_cap = (closing + v_max) / a_max
            if t <= t_cap:
                return distance - t * closing + 0.5 * a_max * t * t
            return distance - t_cap * closing + 0.5 * a_max * t_cap * t_cap + v_max * (t - t_cap)

        # (distance, closing speed) now, per target or obstacle: the same for each of its rows.
        approach: dict[tuple[int | None, int | None], tuple[float, float]] = {}
        for row in problem.collision_rows:
            key = (row.target_index, row.obstacle_index)
            if key not in approach:
                if row.target_index is not None:
                    away = p0 - target_p[0, row.target_index]
                    v_rel = v0 - (target_p[1, row.target_index] - target_p[0, row.target_index]) / self.dt
                else:
                    obs = self.plan.obstacles[row.obstacle_index or 0]
                    away = np.array([p0[0] - obs.position_world[0], p0[1] - obs.position_world[1], 0.0])
                    v_rel = np.array([v0[0], v0[1], 0.0])
                d0 = float(np.linalg.norm(away))
                approach[key] = d0, max(0.0, -float(v_rel @ away) / max(d0, 1e-9))
            d0, closing = approach[key]
            if d0 >= row.radius_m - RELAX_TRIGGER_M:
                continue
            allowed = reach(d0, closing, row.step)
            if allowed < row.radius_m:
                lbg[row.row] = (max(0.1 * row.radius_m, allowed) / row.radius_m) ** 2
        # The geofence: where braking at once cannot keep the drone inside a face, the face bounds
        # each step k at what that braking reaches, and the terminal room-to-stop row (FenceRow) at
        # what it leaves at step N: the stopping point, less one step at the speed still left.
        fence = self.plan.drone.geofence
        stride = dyn.NX + dyn.NU
        offset = 0 if problem.lifted_initial_state else -dyn.NX

        def towards(axis: int, sign: float, bound: float) -> tuple[float, float]:
            # (room to the face (m, < 0 outside), speed towards it (m/s)); sign +1: a min face.
            return sign * (p0[axis] - bound), max(0.0, -sign * float(v0[axis]))

        for axis in range(3):
            for sign, bound in ((1.0, fence.min_world[axis]), (-1.0, fence.max_world[axis])):
                room, closing = towards(axis, sign, bound)
                if room - closing * closing / (2.0 * a_max) >= 0.0:
                    continue
                for k in range(1, self.N + 1):
                    allowed = reach(room, closing, k) - FENCE_SLACK_M
                    if allowed < 0.0:
                        i = k * stride + offset + axis
                        if sign > 0:
                            lbw[i] = bound + allowed
                        else:
                            ubw[i] = bound - allowed
        for fence_row in problem.fence_rows:
            room, closing = towards(fence_row.axis, fence_row.sign, fence_row.bound_m)
            best = room - closing * closing / (2.0 * a_max) - self.dt * max(0.0, closing - a_max * self.N * self.dt)
            if best < FENCE_SLACK_M:
                lbg[fence_row.row] = best - FENCE_SLACK_M
        return lbg, lbw, ubw

    def _accept(self, problem: Problem, out: SolveOutput, params: np.ndarray, x_init: np.ndarray,
                lbg: np.ndarray, lbw: np.ndarray,
                ubw: np.ndarray) -> tuple[bool, np.ndarray, np.ndarray, tuple[Any, Any, Any]]:
        """Whether a solver answer is usable: finite and within every bound and constraint."""
        X, U = problem.unpack_w(np.where(np.isfinite(out.w), out.w, 0.0), x_init)
        if out.status not in (SolveStatus.SUCCESS, SolveStatus.MAX_ITERATIONS) or not np.all(np.isfinite(out.w)):
            return False, X, U, (None, None, None)
        report = problem.report(out.w, params)
        g = np.asarray(report[2], float).ravel()
        viol = max(float(np.max(np.concatenate([lbg - g, g - problem.ubg, [0.0]]))),
                   float(np.max(np.concatenate([lbw - out.w, out.w - ubw, [0.0]]))))
        return bool(np.isfinite(viol) and viol <= FEASIBILITY_TOL), X, U, report

    def _target_params(self, predictions: Mapping[str, TargetPrediction]) -> tuple[np.ndarray, np.ndarray]:
        N = self.N
        nt = len(self.plan.targets)
        target_p = np.zeros((N + 1, nt, 3))
        target_R = np.zeros((N + 1, nt, 3, 3))
        for i, tgt in enumerate(self.plan.targets):
            if tgt.name not in predictions:
                msg = f'no prediction for target {tgt.name!r} (got {sorted(predictions)!r})'
                raise MpcError(msg)
            pred = predictions[tgt.name]
            p, R = np.asarray(pred.p_world, float), np.asarray(pred.R_wt, float)
            if p.shape != (N + 1, 3) or R.shape != (N + 1, 3, 3):
                msg = (f'prediction of {tgt.name!r} has shapes {p.shape!r} and {R.shape!r}, '
                       f'expected ({N + 1}, 3) and ({N + 1}, 3, 3)')
                raise MpcError(msg)
            if not (np.all(np.isfinite(p)) and np.all(np.isfinite(R))):
                msg = f'prediction of {tgt.name!r} is not finite'
                raise MpcError(msg)
            target_p[:, i] = p
            target_R[:, i] = R
        return target_p, target_R

    def _boxes_now(self, x: np.ndarray, target_p: np.ndarray) -> list[tuple[float, float, float, float, float]]:
        """(u_left, u_right, v_top, v_bottom, depth) of every occluder's image box at the current state."""
        cam = self.plan.camera
        K = optics.calibration_matrix(cam, float(x[dyn.FOCAL]))
        R = dyn.rotation_of(x)
        out = []
        for o in self._occluders:
            c = target_p[o.target_index] if o.target_index is not None else np.asarray(o.center_world)
            u, v, z = optics.project(c, x[dyn.P], R, K)
            zz = max(float(z), 1e-6)
            hw = K[0, 0] * 0.5 * o.width_m / zz
            hh = K[1, 1] * 0.5 * o.height_m / zz
            out.append((float(u) - hw, float(u) + hw, float(v) - hh, float(v) + hh, float(z)))
        return out

    def _occlusion_coefficients(self, x: np.ndarray, target_p0: np.ndarray, target_R0: np.ndarray,
                                seg_idx: list[int]) -> np.ndarray:
        """Per step and pair (c_ij, c_ji): the eq. occ rule picked from the configuration at k_0."""
        occ = np.zeros((self.N + 1, len(self._pairs), 2))
        if not self._pairs:
            return occ
        boxes = self._boxes_now(x, target_p0)
        names = [o.name for o in self._occluders]
        memory: dict[int, int] = {}
        for q, (i, j) in enumerate(self._pairs):
            bi, bj = boxes[i], boxes[j]
            if bi[4] <= 0 or bj[4] <= 0:
                continue
            # A pair ordered on the previous tick stays ordered while its boxes are still side by
            # side, even if they are vertically apart for a moment (otherwise the rule of eq. occ2
            # drops out while the drone passes over or under one of them, and they then overlap).
            vertical_overlap = bi[2] < bj[3] and bj[2] < bi[3]
            if not vertical_overlap and q not in self._occ_memory:
                continue
            # The tolerance keeps the rule on while the previous tick held the boxes exactly touching.
            if bi[1] <= bj[0] + OCCLUSION_TOUCH_PX and self._occ_memory.get(q, 0) == 0:
                col = 0  # i left of j: keep u_right(i) ≤ u_left(j)
            elif bj[1] <= bi[0] + OCCLUSION_TOUCH_PX and self._occ_memory.get(q, 1) == 1:
                col = 1
            else:
                continue  # already overlapping: the rule of eq. occ2 does not apply
            memory[q] = col
            for k in range(1, self.N + 1):
                listed = self.plan.segments[seg_idx[k]].avoid_occlusion
                if names[i] in listed and names[j] in listed:
                    occ[k, q, col] = 1.0
        self._occ_memory = memory
        return occ

    def _initial_guess(self, t_s: float, x_init: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The previous solution shifted by the elapsed steps, or a zero-input rollout."""
        N = self.N
        if self._prev is None:
            U = np.zeros((N, dyn.NU))
            return self._rollout(x_init, U), U
        t_prev, Xp, Up = self._prev
        shift = int(min(N, max(1, round((t_s - t_prev) / self.dt))))
        U = np.concatenate([Up[shift:], np.repeat(Up[-1:], shift, axis=0)])
        X = np.concatenate([Xp[shift:], np.zeros((shift, dyn.NX))])
        for k in range(N + 1 - shift, N + 1):
            X[k] = dyn.step(X[k - 1], U[k - 1], self.dt)
        X[0] = x_init
        return X, U

    def _rollout(self, x_init: np.ndarray, U: np.ndarray, brake_from: int | None = None) -> np.ndarray:
        """States from ``x_init`` under ``U`` (clipped to bounds); from ``brake_from`` on, brake to rest."""
        X = np.empty((self.N + 1, dyn.NX))
        X[0] = x_init
        for k in range(self.N):
            if brake_from is not None and k >= brake_from:
                U[k] = 0.0
                U[k, dyn.ACC] = -X[k, dyn.V] / self.dt
            U[k] = np.clip(U[k], self._lbu, self._ubu)
            X[k + 1] = dyn.step(X[k], U[k], self.dt)
        return X

    def _fallback_plan(self, t_s: float, x_init: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The previous solution's inputs shifted and replayed from the current state, then braking.

        Without a previous solution, or when the previous tick was already a fallback (a stale plan
        is not replayed twice), a hold: brake to rest, gimbal and lens still.
        """
        N = self.N
        if self._prev is None or self._prev_fallback:
            U = np.zeros((N, dyn.NU))
            return self._rollout(x_init, U, brake_from=0), U
        t_prev, _, Up = self._prev
        shift = int(min(N, max(1, round((t_s - t_prev) / self.dt))))
        U = np.concatenate([Up[shift:], np.zeros((shift, dyn.NU))])
        X = self._rollout(x_init, U, brake_from=N - shift)
        return X, U


__all__ = ['FEASIBILITY_TOL', 'OCCLUSION_TOUCH_PX', 'RELAX_TRIGGER_M', 'Controller']
