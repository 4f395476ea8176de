"""The CineMPC optimal control problem (paper eq. main_cost) as one parametrised CasADi NLP.

One :class:`Problem` is built per *window* of consecutive plan segments that a horizon can
span.  Every step k of the horizon evaluates the cost of each segment of the window, weighted
by a 0/1 mask parameter that says whether the segment owns that step's own time, so a horizon
straddling a sequence switch sees both sequences without any graph being rebuilt.

Decision variables, in stage order (what fatrop's structure detection needs):
``w = (x_0, u_0, x_1, u_1, …, x_N)``; the state and input layout is in
:mod:`runtime.mpc.dynamics`.  Parameters: per step k its plan time t_k,
the segment masks, each target's predicted position and orientation, and the occlusion rule
coefficients.

Cost, per step, in the paper's units (the objective multiplies their sum by
:data:`OBJECTIVE_SCALE` so that Ipopt and fatrop see gradients of order 1–100):

- J_DoF (eq. dof-cost): w_Dn (Dn − Dn*)² in m², from the *state's* f, F and A.  The far limit
  is infinite for F ≥ H, so the far term uses the inverse far limit, which is finite and smooth
  for every F: w_Df (Df*² (1/Df − 1/Df*))² = w_Df (Df − Df*)² (Df*/Df)².  It equals the
  paper's term to first order near the goal and tends to w_Df Df*² (not ∞) when Df = ∞.
- J_im (eq. im-cost): Σ w_u (u − u*)² + w_v (v − v*)² in px² over every framed point.
- J_p (eq. kind-cost): the paper's unsquared Frobenius norm has a kink at its minimum, so the
  rotation term is the *squared* one, w_R ‖R_wc − R*_wc‖²_F, summed entry by entry (on
  rotations it equals w_R · 2 (3 − tr(R*_wcᵀ R_wc)) and ‖R_dt − R*_dt‖²_F; off them, e.g. at an
  interior-point iterate that breaks the dynamics, it stays convex in R), plus w_d (d − d*)² in
  m².  It also holds the level-horizon penalty :data:`LEVEL_WEIGHT` · R[2, 1]² (R[2, 1]: world z
  of the camera's left axis; a real gimbal has no roll).  The horizon is also *constrained*:
  |R[2, 1]| ≤ :data:`LEVEL_TOL` from step 1 on (a bound on the state, so cheap); a start rolled by
  up to ΔT·Ω_max still recovers.
- J_f (eq. jf-cost): w_f (f − f*)² with f in **mm**, the unit the paper's weights are for.
- total: J_DoF + J_im + J_p + J_f + :data:`INPUT_WEIGHT` · Σ (u_i / u_max,i)², a small input
  regularisation that makes the optimum unique where the shot leaves a direction free.

Desired viewpoint R*_wc = R_wt R*_tc: the camera sits at azimuth α around the target's up axis
(from its forward axis, positive to its left) and elevation ε above its horizontal plane, and
looks at the target's centre with a level horizon.  With e = (cosε cosα, cosε sinα, sinε) in
the target frame, the camera axes are x = −e, y = (sinα, −cosα, 0), z = x × y.

The objective is Σ_{k=1..N} of the stage totals (step 0 is the measured state, a constant) plus
the regularisation of u_0.

Constraints: x_0 = current state (through its bounds, or as a parameter); the dynamics; input
bounds (eq. inputConstraints); state bounds (eq. stateConstraints: geofence, speed
‖v‖ ≤ v_max, intrinsic ranges, gimbal pitch via R[2, 0] = −sin(pitch); none on a state its
input cannot move, a fixed intrinsic or a gimbal with rate 0); collision
(eq. collisionConstraints) ‖p − p_t‖ ≥ d_min from every target centre and, horizontally,
d_min + radius from every obstacle axis (always, for every target and obstacle: d_min is a
safety bound of C), and at step N that distance plus the braking distance from the closing
speed s (relative velocity towards the object), ΔT·s + s²/(2 a_max), so that the drone can
still stop after the horizon (without it a short horizon steers into a
constraint it can no longer satisfy one tick later); the same at the geofence: at step N, every
finite face leaves room for the braking distance of the velocity towards it (the state bounds
alone let a plan end at the floor still descending), unless that distance at full speed is
below :data:`FENCE_ROWS_MIN_BRAKING_M`; occlusion
(eq. occ): for a pair (i, j) whose boxes at k_0 overlap vertically with i fully left of j, box
i's right edge stays left of box j's left edge, a linear inequality in pixels (normalised by
the image width) switched on per step by a parameter (the controller chooses the rule, see
``controller.py``).  Bounds and path constraints apply from step 1 on; the controller relaxes
the geofence and collision bounds of the first steps to what is reachable when the measured
state is (or is about to be) on the wrong side of them, or too fast towards a face of the
geofence to stop before it, so a tracking error never makes the problem infeasible.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from runtime import optics
from runtime.mpc import dynamics as dyn
from runtime.mpc.errors import MpcError
from shotlang import expr as sexpr
from shotlang.plan import Plan, Segment

#: Multiplies the objective (paper units) for the solver.
OBJECTIVE_SCALE = 1e-3
#: Weight of R[2, 1]² (level horizon), paper units.
LEVEL_WEIGHT = 1e4
#: Bound on |R[2, 1]| from step 1 on: sin(0.1°), a level horizon for any practical purpose.
LEVEL_TOL = math.sin(math.radians(0.1))
#: Weight of the input regularisation Σ (u_i/u_max,i)², paper units (1 ≈ one px² of framing error).
INPUT_WEIGHT = 1.0
#: Unit of the focal length in J_f (the paper's weights are for mm).
FOCAL_UNIT_M = 1e-3
_DIST_EPS2 = 1e-6
#: The speed row is ‖v‖² / (v_max · max(v_max, this)) ≤ v_max / max(v_max, this): ‖v‖² / v_max² ≤ 1
#: for any v_max of at least this (m/s), and below it a curvature of at most 2 / (v_max · this).
#: With the 1 mm/s bound that holds the drone still in examples/e5_focus_pull.yaml, ‖v‖² / v_max²
#: (curvature 2e6) left fatrop's inertia correction without end on 7 of 96 ticks flown with
#: image perception; at 1 cm/s on none, and fatrop answers 94 of the 96 (at 10 cm/s 87, at 1 m/s
#: 90).  Applied to every v_max, 1 cm/s cost the 1-target benchmark at N = 20 one iteration a tick.
SPEED_SCALE_MIN_M_S = 0.01
#: The terminal geofence rows (room to stop at step N) are left out when the braking distance at
#: full speed, ΔT·v_max + v_max²/(2 a_max), is below this (m): the state bounds alone then keep
#: the drone within it of the geofence.  At E5's 1 mm/s (0.3 mm) the rows only added curvature
#: (their smooth maximum is sharpest at zero speed): fatrop handed 4 of E5's 96 ticks (images)
#: to Ipopt with them, none without.
FENCE_ROWS_MIN_BRAKING_M = 0.01
#: Keep x_0 among the decision variables (fixed through its bounds) rather than as a parameter.
#: As a parameter it saves 18 variables and fatrop 18 equality rows at stage 0: 0.1–0.3 ms of a
#: 5 ms tick at 3 targets, N = 20 (alternate-tick A/B), same iterations and optimum.
LIFT_INITIAL_STATE = False


def viewpoint_rotation_tc(azimuth_rad: Any, elevation_rad: Any, lib: Any = np) -> Any:
    """R*_tc: camera axes in the target frame for a camera at (α, ε) looking at the target, level."""
    ca_, sa = lib.cos(azimuth_rad), lib.sin(azimuth_rad)
    ce, se = lib.cos(elevation_rad), lib.sin(elevation_rad)
    x = [-ce * ca_, -ce * sa, -se]
    y = [sa, -ca_, 0.0 * sa]
    z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]]
    if lib is ca:
        return ca.horzcat(ca.vertcat(*x), ca.vertcat(*y), ca.vertcat(*z))
    return np.column_stack([np.array(x, float), np.array(y, float), np.array(z, float)])


@dataclass(frozen=True)
class Occluder:
    """Something whose image box enters the occlusion rule: a target (predicted) or an obstacle (fixed)."""

    name: str
    width_m: float
    height_m: float
    target_index: int | None  # index into plan.targets, None for an obstacle
    center_world: tuple[float, float, float] | None  # obstacles only


def occluders(plan: Plan) -> tuple[Occluder, ...]:
    """Every target or obstacle named in some segment's ``avoid_occlusion``, in plan order."""
    named = {n for seg in plan.segments for n in seg.avoid_occlusion}
    out: list[Occluder] = []
    for i, tgt in enumerate(plan.targets):
        if tgt.name in named:
            out.append(Occluder(tgt.name, tgt.width_m, tgt.height_m, i, None))
    for obs in plan.obstacles:
        if obs.name in named:
            x, y, z = obs.position_world
            out.append(Occluder(obs.name, 2 * obs.radius_m, obs.height_m, None, (x, y, z + 0.5 * obs.height_m)))
    known = {o.name for o in out}
    unknown = sorted(named - known)
    if unknown:
        msg = f'avoid_occlusion names {unknown!r}, which are neither targets nor obstacles'
        raise MpcError(msg)
    return tuple(out)


def occlusion_pairs(plan: Plan) -> tuple[tuple[int, int], ...]:
    """Index pairs (i < j) into :func:`occluders` that some segment asks to keep apart."""
    occ = occluders(plan)
    names = [o.name for o in occ]
    pairs = set()
    for seg in plan.segments:
        listed = [names.index(n) for n in seg.avoid_occlusion]
        for a in listed:
            for b in listed:
                if a < b:
                    pairs.add((a, b))
    return tuple(sorted(pairs))


@dataclass(frozen=True)
class CollisionRow:
    """One collision row of g: (distance / radius)² ≥ lower bound at step ``step``."""

    row: int
    step: int
    target_index: int | None  # into plan.targets (3-D distance to the centre)
    obstacle_index: int | None  # into plan.obstacles (horizontal distance to the axis)
    radius_m: float  # d_min (+ obstacle radius), without the terminal braking margin


@dataclass(frozen=True)
class FenceRow:
    """One terminal geofence row of g: room to stop inside one face of the geofence at step N (m) ≥ 0.

    The row is ``sign · (p_N[axis] − bound_m)`` less the braking distance of the velocity towards
    the face (see :func:`_braking_margin`): ``sign`` is +1 for a floor (min) face, −1 for a max face.
    """

    row: int
    axis: int
    sign: float
    bound_m: float


@dataclass(frozen=True)
class StepParams:
    """Index layout of one step's parameter block."""

    n_segments: int
    n_targets: int
    n_pairs: int

    @property
    def size(self) -> int:
        """Number of parameters per step."""
        return 1 + self.n_segments + 12 * self.n_targets + 2 * self.n_pairs


@dataclass
class Problem:
    """One parametrised NLP for a window of segments, with its bounds and a cost-report function."""

    segment_indices: tuple[int, ...]
    nlp: dict[str, Any]
    lbw: np.ndarray
    ubw: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    equality: list[bool]
    step_params: StepParams
    #: costs(w, p) -> (N+1) × 5 matrix of (dof, im, p, f, total) per step.
    costs: ca.Function
    #: constraints(w, p) -> g, to check a returned point against lbg/ubg.
    constraints: ca.Function
    #: The collision rows of g (their lower bound is relaxed when the drone is already too close).
    collision_rows: tuple[CollisionRow, ...]
    #: The terminal geofence rows of g (relaxed when the drone cannot stop inside any more).
    fence_rows: tuple[FenceRow, ...]
    #: objective(w, p) -> the objective in paper units (without OBJECTIVE_SCALE).
    objective: ca.Function
    #: report(w, p) -> (costs, objective, g) in one evaluation, for the controller's checks.
    report: ca.Function
    horizon_steps: int
    #: x_0 is a decision variable fixed by its bounds (else a parameter, first in p).
    lifted_initial_state: bool = True

    def bounds_with_initial_state(self, x_init: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lbw, ubw) with x_0 fixed to ``x_init``."""
        lbw, ubw = self.lbw.copy(), self.ubw.copy()
        if self.lifted_initial_state:
            lbw[:dyn.NX] = x_init
            ubw[:dyn.NX] = x_init
        return lbw, ubw

    def pack_w(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Decision vector of a trajectory (X (N+1, NX), U (N, NU))."""
        w = pack(X, U)
        return w if self.lifted_initial_state else w[dyn.NX:]

    def unpack_w(self, w: np.ndarray, x_init: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(X, U) of a decision vector."""
        full = w if self.lifted_initial_state else np.concatenate([x_init, w])
        return unpack(full, self.horizon_steps)

    def pack_params(self, x_init: np.ndarray, t_steps: np.ndarray, masks: np.ndarray, target_p: np.ndarray,
                    target_R: np.ndarray, occ: np.ndarray) -> np.ndarray:
        """Parameter vector: [x_init unless lifted], then per step [t, masks, target p, R, occ (2 per pair)]."""
        N = self.horizon_steps
        blocks: list[np.ndarray] = [] if self.lifted_initial_state else [np.asarray(x_init, float)]
        for k in range(N + 1):
            blocks.append(np.array([t_steps[k]]))
            blocks.append(masks[k])
            blocks.append(target_p[k].reshape(-1))
            blocks.append(np.concatenate([R.reshape(9, order='F') for R in target_R[k]]) if len(target_R[k])
                          else np.zeros(0))
            blocks.append(occ[k].reshape(-1))
        return np.concatenate(blocks)


def _segment_env(seg: Segment, t: Any, distance: Any) -> sexpr.Env:
    progress = ca.fmin(ca.fmax((t - seg.t0_s) / max(seg.duration_s, 1e-9), 0.0), 1.0)
    variables = {'t': t, 'seq_t': t - seg.t0_s, 'duration': seg.duration_s, 'progress': progress}
    return sexpr.Env(variables, distance, backend=ca)


def _stage_residuals(plan: Plan, seg: Segment, x: Any, t: Any, tp: dict[str, Any],
                     tR: dict[str, Any]) -> dict[str, list[Any]]:
    """The residuals of segment ``seg``'s four cost terms at one step, as SX expressions.

    Each term is the sum of squares of its residuals (paper units, weights folded in as √w): the
    objective is a sum of squares.
    """
    cam = plan.camera
    p, Rwc = x[dyn.P], ca.reshape(x[dyn.R], 3, 3)
    f, F, A = x[dyn.FOCAL], x[dyn.FOCUS], x[dyn.APERTURE]

    def distance(name: str) -> Any:
        if name not in tp:
            msg = f'distance({name!r}) in segment {seg.name!r} names no target'
            raise MpcError(msg)
        d = tp[name] - p
        return ca.sqrt(ca.dot(d, d) + _DIST_EPS2)

    env = _segment_env(seg, t, distance)
    res: dict[str, list[Any]] = {'dof': [], 'im': [], 'p': [], 'f': []}
    c = cam.circle_of_confusion_m
    if seg.focus is not None:
        if seg.focus.near_m is not None and seg.focus.weight_near:
            near_goal = sexpr.evaluate(seg.focus.near_m, env)
            res['dof'].append(math.sqrt(seg.focus.weight_near) * (optics.near_limit_m(f, F, A, c) - near_goal))
        if seg.focus.far_m is not None and seg.focus.weight_far:
            far_goal = sexpr.evaluate(seg.focus.far_m, env)
            inv_far = optics.inverse_far_limit_per_m(f, F, A, c)
            res['dof'].append(math.sqrt(seg.focus.weight_far) * far_goal * far_goal * (inv_far - 1.0 / far_goal))
    if seg.frame:
        K = optics.calibration_matrix(cam, f)
        for term in seg.frame:
            if term.target not in tp:
                msg = f'frame term of segment {seg.name!r} names unknown target {term.target!r}'
                raise MpcError(msg)
            spec = plan.target(term.target)
            if term.point not in spec.points:
                msg = f'target {term.target!r} has no point {term.point!r} (has {sorted(spec.points)!r})'
                raise MpcError(msg)
            pt = tp[term.target] + tR[term.target] @ ca.DM(spec.points[term.point])
            u, v, _ = optics.project(pt, p, Rwc, K)
            u_goal, v_goal = sexpr.evaluate(term.u_px, env), sexpr.evaluate(term.v_px, env)
            res['im'] += [math.sqrt(term.weight_u) * (u - u_goal), math.sqrt(term.weight_v) * (v - v_goal)]
    for view in seg.view:
        if view.target not in tp:
            msg = f'view term of segment {seg.name!r} names unknown target {view.target!r}'
            raise MpcError(msg)
        if view.weight_rotation:
            az, el = sexpr.evaluate(view.azimuth_rad, env), sexpr.evaluate(view.elevation_rad, env)
            R_goal = tR[view.target] @ viewpoint_rotation_tc(az, el, ca)
            res['p'].append(math.sqrt(view.weight_rotation) * ca.vec(Rwc - R_goal))
        if view.distance_m is not None and view.weight_distance:
            res['p'].append(math.sqrt(view.weight_distance)
                            * (distance(view.target) - sexpr.evaluate(view.distance_m, env)))
    if seg.focal_length is not None and seg.focal_length.weight:
        goal = sexpr.evaluate(seg.focal_length.value_m, env)
        res['f'].append(math.sqrt(seg.focal_length.weight) * (f - goal) / FOCAL_UNIT_M)
    return res


def _braking_margin(v_rel: Any, away: Any, dt: float, drone: Any) -> Any:
    """Distance (m) needed to stop the approach: one step of travel plus s²/(2 a_max).

    s is the closing speed, the part of the relative velocity ``v_rel`` against ``away`` (the
    vector from the object to the drone), smoothly clipped at 0: flying past is not approaching.
    """
    closing = -ca.dot(v_rel, away) / ca.sqrt(ca.dot(away, away) + 1e-6)
    s = 0.5 * (closing + ca.sqrt(closing * closing + 1e-4))
    return dt * s + s * s / (2.0 * drone.acceleration_max_m_s2)


def input_scale(plan: Plan) -> np.ndarray:
    """u_max per input component (zero bounds count as 1 so the regularisation stays finite)."""
    d, cam = plan.drone, plan.camera
    umax = np.array([d.acceleration_max_m_s2] * 3 + [d.gimbal_rate_max_rad_s] * 3
                    + [cam.focal_length_m.rate_max, cam.focus_distance_m.rate_max, cam.aperture_fnum.rate_max])
    return np.where(umax > 0, umax, 1.0)


def bounds(plan: Plan) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lbx, ubx, lbu, ubu): state bounds for steps ≥ 1 and input bounds."""
    d, cam = plan.drone, plan.camera
    lbx, ubx = np.full(dyn.NX, -np.inf), np.full(dyn.NX, np.inf)
    lbx[dyn.P], ubx[dyn.P] = d.geofence.min_world, d.geofence.max_world
    # Speed is bounded by ‖v‖ ≤ v_max (a path constraint); per-axis bounds would only add rows.
    # A state that its input cannot move (a fixed intrinsic, a gimbal with rate 0) keeps its
    # measured value through the dynamics, and gets no state bound: with lb = ub the bound would
    # repeat that equality at every step, and fatrop (which turns lb = ub into an equality row)
    # cannot factor rank-deficient rows (on examples/e5_focus_pull.yaml its inertia correction
    # never ended); with lb < ub a measured value outside it would make the problem infeasible.
    if d.gimbal_rate_max_rad_s > 0:
        # R[2, 0] = −sin(pitch), pitch positive down.
        lbx[dyn.R20], ubx[dyn.R20] = -math.sin(d.gimbal_pitch_max_rad), -math.sin(d.gimbal_pitch_min_rad)
        lbx[dyn.R21], ubx[dyn.R21] = -LEVEL_TOL, LEVEL_TOL
    lens = (cam.focal_length_m, cam.focus_distance_m, cam.aperture_fnum)
    for i, lim in zip((dyn.FOCAL, dyn.FOCUS, dyn.APERTURE), lens, strict=True):
        if not lim.fixed:
            lbx[i], ubx[i] = lim.min, lim.max
    amax, gmax = d.acceleration_max_m_s2, d.gimbal_rate_max_rad_s
    rates = [0.0 if lim.fixed else lim.rate_max for lim in lens]
    ubu = np.array([amax] * 3 + [gmax] * 3 + rates, float)
    return lbx, ubx, -ubu, ubu


def build_problem(plan: Plan, segment_indices: Sequence[int]) -> Problem:
    """The NLP for a horizon whose steps lie in ``plan.segments[segment_indices]`` (consecutive)."""
    N, dt = plan.controller.horizon_steps, plan.controller.dt_s
    segs = [plan.segments[i] for i in segment_indices]
    targets = plan.targets
    occ = occluders(plan)
    pairs = occlusion_pairs(plan)
    sp = StepParams(len(segs), len(targets), len(pairs))
    cam, drone = plan.camera, plan.drone
    bx, _ = optics.pixels_per_metre(cam)

    lifted = LIFT_INITIAL_STATE
    X = [ca.SX.sym(f'x{k}', dyn.NX) for k in range(N + 1)]
    U = [ca.SX.sym(f'u{k}', dyn.NU) for k in range(N)]
    Pk = [ca.SX.sym(f'p{k}', sp.size) for k in range(N + 1)]
    uscale = input_scale(plan)
    lbx, ubx, lbu, ubu = bounds(plan)

    g: list[Any] = []
    lbg: list[np.ndarray] = []
    ubg: list[np.ndarray] = []
    equality: list[bool] = []

    collision_rows: list[CollisionRow] = []
    fence_rows: list[FenceRow] = []

    def add(expr: Any, lo: Any, hi: Any, eq: bool) -> None:
        """Append constraint rows lo ≤ expr ≤ hi."""
        n = expr.numel()
        g.append(expr)
        lbg.append(np.broadcast_to(np.asarray(lo, float), (n,)).copy())
        ubg.append(np.broadcast_to(np.asarray(hi, float), (n,)).copy())
        equality.extend([eq] * n)

    stage_costs = []
    residuals: list[Any] = []
    for k in range(N + 1):
        x, par = X[k], Pk[k]
        t = par[0]
        masks = par[1:1 + sp.n_segments]
        off = 1 + sp.n_segments
        tp = {tgt.name: par[off + 3 * i: off + 3 * i + 3] for i, tgt in enumerate(targets)}
        off += 3 * sp.n_targets
        tR = {tgt.name: ca.reshape(par[off + 9 * i: off + 9 * i + 9], 3, 3) for i, tgt in enumerate(targets)}
        off += 9 * sp.n_targets
        occ_coef = par[off: off + 2 * sp.n_pairs]
        if k == 0:
            prev_tp = tp

        stage_res: dict[str, list[Any]] = {'dof': [], 'im': [], 'p': [], 'f': []}
        for s, seg in enumerate(segs):
            # A 0/1 mask times a residual squares to the mask times the residual's square.
            for key, rs in _stage_residuals(plan, seg, x, t, tp, tR).items():
                stage_res[key] += [masks[s] * r for r in rs]
        stage_res['p'].append(math.sqrt(LEVEL_WEIGHT) * x[dyn.R21])
        reg_res = math.sqrt(INPUT_WEIGHT) * U[k] / uscale if k < N else ca.SX(0, 1)
        terms = {key: ca.sumsqr(ca.vertcat(*rs)) if rs else ca.SX(0.0) for key, rs in stage_res.items()}
        total = terms['dof'] + terms['im'] + terms['p'] + terms['f'] + ca.sumsqr(reg_res)
        stage_costs.append(ca.horzcat(terms['dof'], terms['im'], terms['p'], terms['f'], total))
        # Step 0 is the measured state, a constant: only u_0's regularisation counts there.
        residuals.append(ca.vertcat(*[r for rs in stage_res.values() for r in rs], reg_res) if k >= 1 else reg_res)

        # fatrop's structure detection wants, per stage, the dynamics gap and then the path
        # constraints of that stage's state; x_0 is fixed through its bounds at solve time.
        if k < N:
            add(X[k + 1] - dyn.step(x, U[k], dt, drone.gimbal_rate_max_rad_s), 0.0, 0.0, True)
        if k == N - 1:
            prev_tp = tp
        if k >= 1:
            v = x[dyn.V]
            vmax = drone.velocity_max_m_s
            speed_scale = vmax * max(vmax, SPEED_SCALE_MIN_M_S)  # m²/s²
            add(ca.dot(v, v) / speed_scale, -np.inf, vmax**2 / speed_scale, False)
            p = x[dyn.P]
            dmin = drone.safety_distance_m
            for i, tgt in enumerate(targets):
                d = p - tp[tgt.name]
                radius = dmin
                if k == N:
                    radius = dmin + _braking_margin(v - (tp[tgt.name] - prev_tp[tgt.name]) / dt, d, dt, drone)
                collision_rows.append(CollisionRow(len(equality), k, i, None, dmin))
                add(ca.dot(d, d) / radius**2, 1.0, np.inf, False)
            for j, obs in enumerate(plan.obstacles):
                d = p[0:2] - ca.DM(obs.position_world[0:2])
                radius = dmin + obs.radius_m
                collision_rows.append(CollisionRow(len(equality), k, None, j, radius))
                if k == N:
                    radius = radius + _braking_margin(ca.vertcat(v[0], v[1], 0.0), ca.vertcat(d, 0.0), dt, drone)
                add(ca.dot(d, d) / radius**2, 1.0, np.inf, False)
            if pairs:
                K = optics.calibration_matrix(cam, x[dyn.FOCAL])
                Rwc = ca.reshape(x[dyn.R], 3, 3)
                boxes = []
                for o in occ:
                    c = tp[targets[o.target_index].name] if o.target_index is not None \
                        else ca.DM(np.asarray(o.center_world, float))
                    u, _, z = optics.project(c, p, Rwc, K)
                    half = bx * x[dyn.FOCAL] * 0.5 * o.width_m / z
                    boxes.append((u - half, u + half))
                for q, (i, j) in enumerate(pairs):
                    c_ij, c_ji = occ_coef[2 * q], occ_coef[2 * q + 1]
                    # Eq. occ, normalised by the image width; the constant keeps a switched-off row at 1 ≥ 0.
                    row = (c_ij * (boxes[j][0] - boxes[i][1]) + c_ji * (boxes[i][0] - boxes[j][1])) \
                        / cam.image_width_px + (1.0 - c_ij - c_ji)
                    add(row, 0.0, np.inf, False)
            if k == N and dt * vmax + vmax**2 / (2.0 * drone.acceleration_max_m_s2) >= FENCE_ROWS_MIN_BRAKING_M:
                # The drone at step N can still stop inside the geofence (its state bounds hold only
                # up to step N: without this a short horizon dives into the floor, e.g.
                # examples/two_people_crossing.yaml, where the next tick cannot brake in time).
                for axis in range(3):
                    for sign, bound in ((1.0, lbx[axis]), (-1.0, ubx[axis])):
                        if np.isfinite(bound):
                            inward = ca.DM(np.eye(3)[axis] * sign)
                            room = sign * (p[axis] - bound) - _braking_margin(v, inward, dt, drone)
                            fence_rows.append(FenceRow(len(equality), axis, sign, float(bound)))
                            add(room, 0.0, np.inf, False)

    w_parts, lbw_parts, ubw_parts = [], [], []
    inf = np.full(dyn.NX, np.inf)
    for k in range(N + 1):
        if k > 0 or lifted:
            w_parts.append(X[k])
            lbw_parts.append(-inf if k == 0 else lbx)
            ubw_parts.append(inf if k == 0 else ubx)
        if k < N:
            w_parts.append(U[k])
            lbw_parts.append(lbu)
            ubw_parts.append(ubu)
    w = ca.vertcat(*w_parts)
    p_all = ca.vertcat(*Pk) if lifted else ca.vertcat(X[0], *Pk)
    objective = ca.sumsqr(ca.vertcat(*residuals))
    # With repeated subexpressions merged (ca.cse), the solvers' Hessian of the Lagrangian has 10 %
    # fewer instructions at 3 targets, N = 20 (94 000), the constraint Jacobian 8 %, and a fatrop
    # tick takes 0.2–0.3 ms less, to the same iterates.
    nlp = {'x': w, 'p': p_all, 'f': ca.cse(OBJECTIVE_SCALE * objective), 'g': ca.cse(ca.vertcat(*g))}
    costs = ca.Function('costs', [w, p_all], [ca.vertcat(*stage_costs)])
    constraints = ca.Function('constraints', [w, p_all], [nlp['g']])
    objective_fn = ca.Function('objective', [w, p_all], [objective])
    report = ca.Function('report', [w, p_all], [ca.vertcat(*stage_costs), objective, nlp['g']])
    return Problem(
        segment_indices=tuple(segment_indices),
        nlp=nlp,
        lbw=np.concatenate(lbw_parts),
        ubw=np.concatenate(ubw_parts),
        lbg=np.concatenate(lbg),
        ubg=np.concatenate(ubg),
        equality=equality,
        step_params=sp,
        costs=costs,
        constraints=constraints,
        collision_rows=tuple(collision_rows),
        fence_rows=tuple(fence_rows),
        objective=objective_fn,
        report=report,
        horizon_steps=N,
        lifted_initial_state=lifted,
    )


def unpack(w: np.ndarray, horizon_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(X (N+1, NX), U (N, NU)) of a decision vector."""
    N = horizon_steps
    stride = dyn.NX + dyn.NU
    X = np.empty((N + 1, dyn.NX))
    U = np.empty((N, dyn.NU))
    for k in range(N + 1):
        X[k] = w[k * stride: k * stride + dyn.NX]
        if k < N:
            U[k] = w[k * stride + dyn.NX: (k + 1) * stride]
    return X, U


def pack(X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """Inverse of :func:`unpack`."""
    parts = []
    for k in range(len(X)):
        parts.append(X[k])
        if k < len(U):
            parts.append(U[k])
    return np.concatenate(parts)


__all__ = ['CollisionRow', 'FENCE_ROWS_MIN_BRAKING_M', 'FOCAL_UNIT_M', 'FenceRow', 'INPUT_WEIGHT', 'LEVEL_TOL',
           'LEVEL_WEIGHT', 'OBJECTIVE_SCALE', 'Occluder', 'Problem', 'StepParams',
           'bounds', 'build_problem', 'input_scale', 'occluders', 'occlusion_pairs', 'pack', 'unpack',
           'viewpoint_rotation_tc']
