# The sweep's full uncertainty class: every link mass (and inertia) scaled
# by one factor, a payload at the flange, every joint's damping scaled, and
# each joint's initial offset q(0) − q_d(0) [rad].
mass_scale: !Uniform {min: 0.7, max: 1.3}
payload_kg: !Uniform {min: 0.0, max: 2.0}
damping_scale: !Uniform {min: 0.5, max: 1.5}
initial_offset_rad: !Uniform {min: -0.15, max: 0.15}
