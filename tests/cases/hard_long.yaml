# Hard scene (tests/hard.rs): the disc stretched for 0.05 s, then left to oscillate for 1.5 s
# (about ten periods of its fundamental mode) on a coarse 24² mesh.
name: hard-long
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [24, 24]}
bodies:
  - disc: {center: [0.5, 0.5], radius: 0.2}
phase_field: {width_cells: 1.5}
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000.0}
# μ_b = 1 Pa·s: μ_b/G = 1e-4 s, far below the disc's period; smaller values let the interface
# layer, sheared by the background flow, go unstable (see ball_bounce.yaml).
background: {viscosity: 1.0}
drives:
  - region: {lower: [0.25, 0.3], upper: [0.36, 0.7]}
    velocity: [-0.1, 0.0]
    release: 0.05
  - region: {lower: [0.64, 0.3], upper: [0.75, 0.7]}
    velocity: [0.1, 0.0]
    release: 0.05
points:
  - {name: left, at: [0.32, 0.5]}
  - {name: right, at: [0.68, 0.5]}
  - {name: top, at: [0.5, 0.68]}
time: {t_end: 1.5, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-4}
output: {fields: false}
# The linear solver is rmt-petsc's default for solid cases (README, `petsc`): the hard scenes
# test that it holds on them (issue 15).
