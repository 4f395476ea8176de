"""The runtime: optics, MPC, simulator, perception, low-level control, loop, bags, report."""
