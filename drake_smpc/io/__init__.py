"""Atomic file writing (imports nothing from the package)."""
