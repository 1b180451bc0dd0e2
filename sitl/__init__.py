"""The composition root: what runs the simulator and the autopilot together. The launcher
(both processes, their ports, logs and tlog), hauv-sitl and its demo, the sweep (sitl.sweep) and
the benches (sitl.bench). The only package that imports both sim and autopilot; nothing
imports it."""
