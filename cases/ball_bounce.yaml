# Paper §3.4, Fig. 8: a rubber-like ball falls under gravity onto the bottom wall (v = 0),
# deforms, bounces and comes back up, twice. Expected: the centre's vertical velocity changes sign
# after each contact, the solid mass is conserved (drift < 1 %), J stays close to 1 (κ/G = 100)
# and the energy never exceeds the work of gravity.
name: ball-bounce
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [48, 48]}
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
# Measured on 2 ranks (2026-12-20): 313 steps (91 rejected); 893 s with the 2 cores shared
# (91 s alone); 2026-12-21 (scripts/check_cases.sh): 313 steps, 70 s. The centre falls from 0.300 to 0.219 m and bounces.
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 340 steps
# (130 rejected), 365 Jacobians for 1645 Newton iterations, 25 s; every expectation met.
expect:
  - {quantity: t_final, value: 0.7, tolerance: 1.0e-9}
  - {quantity: min(center_y), value: 0.2186, tolerance: 0.002}
  - {quantity: last(center_y), value: 0.2238, tolerance: 0.005}
  # measured 0.00064-0.00076 (0.0039 before 2026-12-23); with -ts_adapt_safety 0.80, 0.85, 0.95
  # (1 rank, 2026-12-24) 0.0019, 0.0022, 0.0015: the drift follows the steps through the contacts
  - {quantity: max(mass_drift), min: 0.0, max: 0.003}
  - {quantity: min(J_min), min: 0.997, max: 1.0}                   # measured 0.9979
  - {quantity: max(J_dev_max), min: 0.0, max: 0.003}               # measured 0.0021
  - {quantity: max(total_energy - external_work), max: 1.0e-9}     # energy never exceeds the work
