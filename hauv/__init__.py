"""The vocabulary every process shares and that imports nothing above it: frames and
quaternions, media, mode identity, the port plan, the HIL array layouts, signing keys, and the
mission model and its files."""
