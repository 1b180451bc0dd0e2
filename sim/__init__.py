"""Hybrid-medium physics simulator: the octo-quad in air, in water and across the surface."""
