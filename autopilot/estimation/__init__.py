"""State estimation on sensors (not truth): attitude, height through the surface."""
