# Adaptive variant of beam_stiff.yaml, at 4× its resolution: issue 13's light, stiff beam (G =
# 2.5e4 Pa, κ = 2.5e6 Pa, ρ = 10 kg/m³, t = 0.1 m, L = 2 m between the walls) in a near-void,
# clamped at both walls and sagging from rest for one period.
# The uniform case's 64 × 16 cells put 3.2 cells through the beam: its mass drifts 0.56 % and its
# lowest mid-span is 9 % short of the Lagrangian solver's deflection (0.25 − 0.16662 = 0.08338 m,
# converged: 256 × 13 and 512 × 26 cells in the beam agree to 4e-6 m). Here a 64 × 16 base is
# refined 2 levels around the interface and through the beam (`interior_level`), so the beam and
# its band have 1/128 m cells (12.8 through the thickness) and the background stays at 1/32 m;
# the mesh follows the sag. It gives the uniform 256 × 64 mesh's answers on 55–80 % of its cells
# (docs/accuracy.md, "The beams against a converged reference"). A 96 × 24 base (`--set
# mesh.cells=[96,24]`, 1/192 m cells) brings the lowest mid-span to 0.38 % of the Lagrangian
# solver's, but its mass drift peaks at 0.218 % on the rebound and the run takes 903 s on 2 ranks
# (779 steps; the same section of docs/accuracy.md).
name: beam-stiff-adapt
domain: {lower: [0.0, 0.0], upper: [2.0, 0.5]}
mesh:
  cells: [64, 16]
  adapt: {levels: 2, buffer: 4, interior_level: 2}
bodies:
  - rectangle: {lower: [-0.1, 0.2], upper: [2.1, 0.3]}
material: {shear: 2.5e4, bulk: 2.5e6, density: 10.0}
# μ_b = 1e-3 Pa·s and the default background density (1e-3 ρ_s): a near-void. No interface
# viscosity: its default here, 2e-3 √(ρ_s G) h = 7.8e-3 Pa·s, runs the period in 307 steps and
# 208 s with the lowest mid-span 0.16735 m, but lets the mass drift 0.254 %, past issue 12's
# 0.2 % (scripts/check_cases.sh, 2 ranks, 2026-12-25; cases/README.md).
background: {viscosity: 1.0e-3, interface_viscosity: 0.0}
gravity: [0.0, -9.81]
points:
  - {name: mid, at: [1.0, 0.25]}
# The default step adaptor (rtol = atol = 1e-4, the velocity's error weighed by density and the
# interface Courant limit; formulation §5): every velocity on atol, the near-void's velocity
# would set the step (the case set velocity_error_by_density until it became the default).
time: {t_end: 0.34, dt: 1.0e-3}
output: {interval: 0.01}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`).
# Measured on 2 ranks (2026-12-24): 489 steps (151 rejected), 845 Jacobians for 2819 Newton
# iterations, 12 adaptations (9,088 → 13,030 cells at most, as the band follows the sag), 435 s,
# and 353 s in scripts/check_cases.sh (the same steps; this machine's speed varied by up to 2×). The mid-span
# falls to 0.16740 m: the deflection 0.08260 m is 0.93 % short of the Lagrangian solver's
# 0.08338 m (9.0 % at 64 × 16, 3.3 % at 128 × 32; the uniform 256 × 64 mesh gives 0.16740 m
# too); mass drift ≤ 0.117 % (0.56 % at 64 × 16, 0.35 % at 128 × 32, 0.115 % at 256 × 64);
# J ∈ [0.99924, 1.00103]; φ ≥ −0.025.
expect:
  - {quantity: t_final, value: 0.34, tolerance: 1.0e-9}
  - {quantity: steps, min: 300, max: 800}
  - {quantity: min(mid_y), value: 0.16740, tolerance: 5.0e-4}   # Lagrangian, converged: 0.16662
  - {quantity: max(mass_drift), min: 0.0, max: 0.002}           # measured 0.00117
  - {quantity: min(J_min), min: 0.999, max: 1.0}                # measured 0.99924
  - {quantity: max(J_max), min: 1.0, max: 1.0015}               # measured 1.00103
