# Hard scene (tests/hard.rs): a bar pulled from both ends to λ = 2.55 between the points `left`
# and `right` at 1.35 s, far past the paper's stretches. The drives' relaxation time is 10x
# shorter than the default h/c_p: at the default, the stretched bar's tension makes the small
# driven ends slip (λ = 1.6 at 1.6 s).
name: hard-big-stretch
domain: {lower: [0.0, 0.0], upper: [2.0, 0.6]}
mesh: {cells: [60, 18]}
bodies:
  - rectangle: {lower: [0.75, 0.2], upper: [1.25, 0.4]}
phase_field: {width_cells: 1.5}
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000.0}
# μ_b = 30 Pa·s: with 1 Pa·s the map folds in the interface tail at the shoulders of the neck,
# where background flows in behind the thinning bar (λ = 2.44 at 1.24 s; the negative control in
# tests/hard.rs). Viscous stresses stay below 1 % of the elastic ones (rates of a few 1/s against
# G = 1e4 Pa).
background: {viscosity: 30.0}
drives:
  - region: {lower: [0.7, 0.1], upper: [0.82, 0.5]}
    velocity: [-0.25, 0.0]
    relaxation_time: 1.0e-4
  - region: {lower: [1.18, 0.1], upper: [1.3, 0.5]}
    velocity: [0.25, 0.0]
    relaxation_time: 1.0e-4
points:
  - {name: left, at: [0.8, 0.3]}
  - {name: right, at: [1.2, 0.3]}
time: {t_end: 1.35, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-3}
output: {fields: false}
# The linear solver is rmt-petsc's default for solid cases (README, `petsc`): the hard scenes
# test that it holds on them (issue 15).
