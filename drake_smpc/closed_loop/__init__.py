"""The closed loop: the controller registry, the Diagram around one
controller (``build_closed_loop``) and its simulation (``simulate``).
"""
