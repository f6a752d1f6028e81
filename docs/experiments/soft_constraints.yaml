# The soft-constraint variant of the sliding-mode MPC (docs/method.md §3.4:
# slacks on every state row), with the OSQP settings it prefers: ρ adapted
# every 100 iterations, convergence checked every 25 (Drake's own
# defaults). With the shipped 10 / 5 it needs 3x the iterations.
#   drake-smpc simulate --scenario nominal \
#     --params docs/experiments/soft_constraints.yaml --out out/soft
# Everything not written here keeps its default (the paper's table).
mpc:
  soft_constraints: true
  osqp:
    adaptive_rho_interval: 100
    check_termination: 25
