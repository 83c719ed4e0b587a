# Adaptive variant of ball_bounce.yaml (same scene, twice as fine at the interface). Paper §3.4, Fig. 8: a rubber-like ball falls under gravity onto the bottom wall (v = 0),
# deforms, bounces and comes back up, twice. Expected: the centre's vertical velocity changes sign
# after each contact, the solid mass is conserved (drift < 1 %), J stays close to 1 (κ/G = 100)
# and the energy never exceeds the work of gravity.
name: ball-bounce-adapt
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
# The adaptive variant (issue 12): a 12 × 12 base refined 3 levels around the interface (finest
# cell 1/96, half the uniform case's), so the same interface width w = 0.047 m spans 4.5 cells
# and the mass drift falls; the mesh follows the ball as it falls and bounces. The buffer must
# hold the interface (≥ 4.5 finest cells).
mesh:
  cells: [12, 12]
  adapt: {levels: 3, buffer: 6}
bodies:
  - disc: {center: [0.5, 0.3], radius: 0.15}
# w = 0.047 m (2.25 cells). The mass drift is a resolution error of this interface.
phase_field: {width: 0.047}
material: {shear: 1.0e5, bulk: 1.0e7, density: 1000.0}
# μ_b = 1 Pa·s (glycerol-like; μ_b/G = 1e-5 s, far below the ball's time scales). With 1e-2 the
# interface layer, sheared by the background flow, becomes unstable near t = 0.1 s at 40².
background: {viscosity: 1.0}
gravity: [0.0, -9.81]
# The walls repel the solid within d_c = 2 w, so the interface never reaches the last cell above
# the wall (src/physics/contact.rs). Without contact (--set contact=null) the ball presses it into
# that cell, whose crushed map creates energy: 2.6× the work of gravity at the deepest point, and
# a drift of 0.99 %. The effective wall is d_c minus the penetration (0.025 m) above y = 0.
contact: {distance: 0.094, stiffness: 1.5e5}
points:
  - {name: center, at: [0.5, 0.3]}
  - {name: bottom, at: [0.5, 0.17]}
time: {t_end: 0.7, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-3}
output: {interval: 0.01}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`: MUMPS's
# LU on a Jacobian kept across steps, Newton converged in the step adaptor's error norm).
# Measured on 2 ranks (2026-12-21, scripts/check_cases.sh): 192 steps, 0 adaptations (the band
# of this fixed w covers the ball's whole path), 105 s. The mass drift grows in steps at each
# contact, to 0.98 % (the uniform 48² case: 0.39 %; cases/README.md).
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 230 steps
# (59 rejected), 265 Jacobians for 974 Newton iterations, 73 s; every expectation met.
expect:
  - {quantity: t_final, value: 0.7, tolerance: 1.0e-9}
  - {quantity: min(center_y), value: 0.2178, tolerance: 0.002}           # measured 0.21782
  # measured 0.00062-0.00084 (0.0098 before 2026-12-23); with -ts_adapt_safety 0.80, 0.85, 0.95
  # (1 rank, 2026-12-24) 0.0028, 0.0011, 0.0008: the drift follows the steps through the contacts
  - {quantity: max(mass_drift), min: 0.0, max: 0.003}
  - {quantity: min(J_min), min: 0.997, max: 1.0}                         # measured 0.99738
  - {quantity: max(total_energy - external_work), max: 1.0e-9}
