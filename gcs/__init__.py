"""Ground-station command-line client (built in a later issue)."""
