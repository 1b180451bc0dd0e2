"""The autopilot's shells: the only part of the autopilot that imports pymavlink."""
