# Paper §3.3, Fig. 7: a disc pulled from both sides by material drives until t = 0.2 s, then
# released. Expected: it contracts along the stretch direction after the release and oscillates
# about its initial shape; with no dissipation but the background's, the total energy after the
# release stays constant up to BDF2's numerical dissipation.
name: disc-release
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [64, 64]}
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
    release: 0.2
  - region: {lower: [0.64, 0.3], upper: [0.75, 0.7]}
    velocity: [0.1, 0.0]
    release: 0.2
points:
  - {name: left, at: [0.32, 0.5]}
  - {name: right, at: [0.68, 0.5]}
  - {name: top, at: [0.5, 0.68]}
time: {t_end: 1.0, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-4}
output: {interval: 0.02}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`: MUMPS's
# LU on a Jacobian kept across steps, Newton converged in the step adaptor's error norm).
# From the run of cases/README.md (64², 2 ranks, 424 steps; not re-measured on 2026-12-20,
# when the run was ended by an outside signal after 54 s): the width between `left` and `right`
# in [0.327, 0.394], mass drift ≤ 8.4e-4, J ∈ [0.996, 1.004].
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 425 steps
# (51 rejected), 227 Jacobians for 1751 Newton iterations, 50 s; every expectation met.
expect:
  - {quantity: t_final, value: 1.0, tolerance: 1.0e-9}
  - {quantity: max(right_x - left_x), min: 0.385, max: 0.400}
  - {quantity: min(right_x - left_x), min: 0.320, max: 0.335}
  - {quantity: max(mass_drift), min: 0.0, max: 0.0008}   # measured 0.00040 (0.00083 on the 2×2 rule before 2026-12-24)
  - {quantity: min(J_min), min: 0.995, max: 1.0}
  - {quantity: max(J_max), min: 1.0, max: 1.005}
