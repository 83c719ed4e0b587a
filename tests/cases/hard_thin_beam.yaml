# Hard scene (tests/hard.rs): the clamped beam of tests/cases/beam.yaml (κ/G = 100) with only 3
# cells through its thickness, up to just past the first maximum of the mid-span deflection.
name: hard-thin-beam
domain: {lower: [0.0, 0.0], upper: [1.0, 0.32]}
mesh: {cells: [25, 8]}
bodies:
  - rectangle: {lower: [-0.05, 0.10], upper: [1.05, 0.22]}
phase_field: {width_cells: 1.0}
material: {shear: 2.0e6, bulk: 2.0e8, density: 1000.0}
background: {viscosity: 1.0e-3}
gravity: [0.0, -9.81]
points:
  - {name: mid, at: [0.5, 0.16]}
time: {t_end: 0.06, dt: 2.0e-4, rtol: 1.0e-3, atol: 1.0e-4}
output: {fields: false}
# The linear solver is rmt-petsc's default for solid cases (README, `petsc`): the hard scenes
# test that it holds on them (issue 15).
