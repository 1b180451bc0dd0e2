"""Flight and dive modes; their identity lives in one table (registry.py)."""
