"""The paper's blocks as Drake systems: the reference, the HOFA nominal
model, the sliding-mode MPC, the auxiliary controller, SM-ATMPC's
Diagram (Fig. 2) and the baselines.
"""
