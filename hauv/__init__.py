"""Shared by every process: the one frame and quaternion convention of the project."""
