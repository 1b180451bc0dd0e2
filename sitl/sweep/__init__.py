"""hauv-sitl sweep: seeded campaigns of runs, each flown in one process with the simulator and
the autopilot stepped together (campaign), on a Dask cluster (engine), written to runs.csv,
summary.json and a plot (out, plot); the draws of where a mission is flown (draws) and the
figures read from the simulated truth (truthtrack). The command itself is sitl.sweep.cli."""
