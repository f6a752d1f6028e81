# The constraint study of docs/method.md §14.5: the full arm class, the
# gravity compensation's share, and a sinusoid reference drawn per run
# whose peak joint speeds reach 130 % of the velocity limits (those
# references leave the limits; the controller must keep them).
mass_scale: !Uniform {min: 0.7, max: 1.3}
payload_kg: !Uniform {min: 0.0, max: 2.0}
damping_scale: !Uniform {min: 0.5, max: 1.5}
initial_offset_rad: !Uniform {min: -0.25, max: 0.25}
gravity_compensation: !Uniform {min: 0.8, max: 1.0}
reference:
  frequency_hz: !Uniform {min: 0.15, max: 0.5}
  peak_speed_ratio: !Uniform {min: 0.6, max: 1.3}
  phase_rad: !Uniform {min: 0.0, max: 6.283185307179586}
  offset_fraction: !Uniform {min: -1.0, max: 1.0}
  position_margin_rad: 0.1
  start_inside_limits_rad: 0.07
