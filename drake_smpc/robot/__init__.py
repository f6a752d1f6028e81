"""Driving a robot: the controller and a simulated robot over Drake's LCM
messages (``lcm_loop``)."""
