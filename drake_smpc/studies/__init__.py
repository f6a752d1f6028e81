"""Studies made of many runs: compare, sweep, bench, stiffness (modes)."""
