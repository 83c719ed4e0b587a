# Test case (tests/transport.rs): a disc off the centre carried once around by a rigid rotation
# (ω = 2π rad/s, t_end = 1 s), on a coarse 32 × 32 mesh (h = 1/32) so that a run takes a few
# seconds. After one turn the exact solution is the initial one. Block-Jacobi with exact (LU)
# blocks and a tight ksp_rtol make 1 and 2 ranks agree to ~1e-10.
name: test-rotate
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [32, 32]}
bodies:
  - disc: {center: [0.5, 0.72], radius: 0.12}
phase_field: {width_cells: 2.0}
velocity:
  rotation: {center: [0.5, 0.5], omega: 6.283185307179586}
time: {t_end: 1.0, dt: 0.004, rtol: 1.0e-4, atol: 1.0e-4}
output: {interval: 0.25}
petsc:
  ksp_type: gmres
  pc_type: bjacobi
  sub_pc_type: lu
  ksp_rtol: 1.0e-12
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
