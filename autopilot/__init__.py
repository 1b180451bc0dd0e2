"""Autopilot: the flight and dive controller (built in a later issue)."""
