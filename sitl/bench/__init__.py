"""hauv-sitl bench: the speed of the stack, the simulator and the allocator (cli); its flights
over loopback (flights), the bare pymavlink floor (sim, also `hauv-sim bench`), the allocator
over a recorded corpus (alloc) and this checkout against another (ab)."""
