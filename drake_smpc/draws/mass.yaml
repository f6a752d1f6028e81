# The link masses (and inertias) only: no payload, the nominal friction,
# the scenario's own initial offset.
mass_scale: !Uniform {min: 0.7, max: 1.3}
payload_kg: 0.0
damping_scale: 1.0
initial_offset_rad: null
