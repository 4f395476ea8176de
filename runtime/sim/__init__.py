"""The built-in simulator: moving scene, vehicle dynamics and thin-lens cameras."""

from runtime.sim.errors import SimError
from runtime.sim.renderer import Renderer
from runtime.sim.scene import Scene
from runtime.sim.simulator import Simulator
from runtime.sim.vehicle import Gusts, Vehicle, VehicleLimits

__all__ = ['Gusts', 'Renderer', 'Scene', 'SimError', 'Simulator', 'Vehicle', 'VehicleLimits']
