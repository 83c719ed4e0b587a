# Test case (tests/stabilization.rs): a sharp disc (interface width w = 1 cell) carried once
# around by a rigid rotation (ω = 2π rad/s, t_end = 1 s: a path of 40 cells) on a 32 × 32 mesh.
# Run with `stabilization: none` (plain Galerkin: over/undershoots beyond [−0.05, 1.05]) and with
# the default `supg` (stays within). A fixed step (Courant number ≤ 0.3 on the disc's path)
# keeps the time error out of the comparison: with the adaptive step at rtol = atol = 1e-4 BDF2's
# own dispersion adds ±5 % to either scheme.
name: test-supg-rotate
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [32, 32]}
bodies:
  - disc: {center: [0.5, 0.7], radius: 0.1}
phase_field: {width_cells: 1.0}
velocity:
  rotation: {center: [0.5, 0.5], omega: 6.283185307179586}
time: {t_end: 1.0, dt: 0.005, adaptive: false}
output: {interval: 0.25}
petsc:
  ksp_type: preonly
  pc_type: lu
