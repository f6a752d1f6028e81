"""drake_smpc: sliding mode-based adaptive tube MPC as Drake systems."""
