# Hard scene (tests/hard.rs): the test-size ball (32², R = 0.15 m, κ/G = 100) dropped from a gap
# of 0.3 m onto the bottom wall, twice the 0.15 m of the test-size bounce (impact at 2.4 m/s).
name: hard-ball-high
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [32, 32]}
bodies:
  - disc: {center: [0.5, 0.45], radius: 0.15}
phase_field: {width_cells: 2.0}
material: {shear: 1.0e5, bulk: 1.0e7, density: 1000.0}
# μ_b = 1 Pa·s (glycerol-like; μ_b/G = 1e-5 s, far below the ball's time scales). With 1e-2 the
# interface layer, sheared by the background flow, becomes unstable near t = 0.1 s at 40².
background: {viscosity: 1.0}
gravity: [0.0, -9.81]
# Contact: the walls repel the solid within d_c = 0.125 m (4 cells, 2 interface widths), so the
# diffuse interface never reaches the last cell above the wall, where the squeezed background
# film would crush it. k = 1.5e5 1/s² stops the ball about 0.04 m inside the range. Without it
# (contact: null) the crushed cell creates energy: excess 151 %, drift 3.6 %.
contact: {distance: 0.125, stiffness: 1.5e5}
points:
  - {name: center, at: [0.5, 0.45]}
  - {name: bottom, at: [0.5, 0.32]}
time: {t_end: 0.5, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-3}
output: {fields: false}
# The linear solver is rmt-petsc's default for solid cases (README, `petsc`): the hard scenes
# test that it holds on them (issue 15).
