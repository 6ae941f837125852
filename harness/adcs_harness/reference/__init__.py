"""Independent numpy reference model of the FSW step and the plant, and the step-by-step comparison.

See docs/reference-model.md. Modules: fsw (ReferenceFsw), plant
(ReferencePlant, RK4 gyrostat), compare (compare_run -> compare.json); the quaternion algebra is the package's
adcs_harness.quat (conventions of docs/sim.md).
"""
