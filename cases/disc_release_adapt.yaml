# Adaptive variant of disc_release.yaml (same scene, same finest cell).
# Paper §3.3, Fig. 7: a disc pulled from both sides by material drives until t = 0.2 s, then
# released. Expected: it contracts along the stretch direction after the release and oscillates
# about its initial shape; with no dissipation but the background's, the total energy after the
# release stays constant up to BDF2's numerical dissipation.
name: disc-release-adapt
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
# The adaptive variant (issue 12): a 32 × 32 base refined 1 level around the interface and through the disc (`interior_level`), so the disc and its band have the uniform case's 1/64 cells and the background 1/32; the mesh follows the disc as it is stretched and released.
mesh:
  cells: [32, 32]
  adapt: {levels: 1, buffer: 3, interior_level: 1}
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
# Measured on 2 ranks (2026-12-21, scripts/check_cases.sh): 428 steps (the uniform case: 424);
# the uniform case's results to 1e-4 (largest extension 0.39370 against 0.39365 m).
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 426 steps
# (55 rejected), 219 Jacobians for 1632 Newton iterations, 28 s; every expectation met.
expect:
  - {quantity: t_final, value: 1.0, tolerance: 1.0e-9}
  - {quantity: max(right_x - left_x), min: 0.385, max: 0.4}     # measured 0.39370
  - {quantity: min(right_x - left_x), min: 0.32, max: 0.335}    # measured 0.32710
  - {quantity: max(mass_drift), min: 0.0, max: 0.0008}          # measured 0.00040 (0.00084 on the 2×2 rule)
  - {quantity: min(J_min), min: 0.995, max: 1.0}                # measured 0.99605
  - {quantity: max(J_max), min: 1.0, max: 1.005}                # measured 1.00402
