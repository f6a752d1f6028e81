"""The arm: its description (model file, driven and locked joints), the
MultibodyPlant, the firmware's gravity model and the per-Context
uncertainty (masses, payload, damping).
"""
