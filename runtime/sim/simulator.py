"""The built-in simulator: scene, vehicle and cameras behind one small interface for the loop."""

from __future__ import annotations

import math

from runtime.frame import CameraFrame
from runtime.lowlevel import Setpoint
from runtime.sim.renderer import Renderer
from runtime.sim.scene import Scene
from runtime.sim.vehicle import Vehicle, VehicleLimits
from runtime.state import TargetState, VehicleState
from shotlang.plan import Plan


class Simulator:
    """Plays a Plan's scene: targets move, the vehicle follows setpoints, cameras render (truth included).

    The perception camera sits on the gimbal at the cine camera's position and orientation, so
    both images share one pose (``CameraFrame.p_world``/``R_wc``).
    """

    def __init__(self, plan: Plan, seed: int = 0, render_scale: float = 1.0,
                 limits: VehicleLimits | None = None) -> None:
        self.plan = plan
        self.seed = seed
        self.scene = Scene(plan)
        self.vehicle = Vehicle(plan, limits=limits, seed=seed)
        self.renderer = Renderer(plan, seed=seed, scale=render_scale)

    @property
    def t_s(self) -> float:
        """Simulated plan time (s)."""
        return self.vehicle.t_s

    def vehicle_state(self) -> VehicleState:
        """True state of the drone, gimbal and lens."""
        return self.vehicle.state()

    def targets(self) -> tuple[TargetState, ...]:
        """True state of every target (Plan order)."""
        return self.scene.target_states(self.t_s)

    def apply(self, setpoint: Setpoint, dt_s: float) -> None:
        """Advance the physics ``dt_s`` seconds toward ``setpoint`` (the scene moves with time)."""
        self.vehicle.step(setpoint, dt_s)

    def render_cine(self) -> CameraFrame:
        """The cine camera's thin-lens image with aligned true depth, K of the current focal length."""
        return self.renderer.render_cine(self.vehicle_state(), self.targets())

    def render_perception(self) -> CameraFrame:
        """The RGB-D perception camera's image and noisy depth."""
        return self.renderer.render_perception(self.vehicle_state(), self.targets())

    def distances_m(self) -> dict[str, float]:
        """Distance (m) from the drone to each target's centre and each obstacle's surface."""
        return self.scene.distances_m(self.vehicle.p_world, self.t_s)

    def min_distance_to_obstacles(self) -> float:
        """Smallest distance (m) from the drone to an obstacle's surface (inf without obstacles)."""
        names = {ob.name for ob in self.plan.obstacles}
        return min((d for n, d in self.distances_m().items() if n in names), default=math.inf)

    def min_distance_to_targets(self) -> float:
        """Smallest distance (m) from the drone to a target's centre (inf without targets)."""
        names = {t.name for t in self.plan.targets}
        return min((d for n, d in self.distances_m().items() if n in names), default=math.inf)


__all__ = ['Simulator']
