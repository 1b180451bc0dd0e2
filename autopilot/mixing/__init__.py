"""Geometry -> effectiveness -> allocation for the vehicle file's rotor table, rebuilt per tick
from each rotor's medium."""
