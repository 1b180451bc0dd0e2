"""The autopilot: estimation, modes, control, mixing and the interface cut in a pure tick
(loop), the commander, failsafes and pre-arm checks, and the MAVLink shells (link) to the
simulator and the ground stations."""
