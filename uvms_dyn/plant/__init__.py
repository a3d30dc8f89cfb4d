"""The plant: the arm model, its URDF reader, hydrodynamics, water, actuators, dynamics.

This wing imports nothing from the wings above it (experiment, analysis, viz,
the orchestrators, the CLI); ``tests/test_import_rule.py`` enforces it.
"""
