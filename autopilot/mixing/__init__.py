"""Geometry -> effectiveness -> allocation for the dual coaxial X8, rebuilt per tick from each
rotor's medium."""
