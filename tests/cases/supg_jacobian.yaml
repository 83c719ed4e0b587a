# Test case (tests/stabilization.rs): the transport problem with SUPG on a small mesh, for
# `-snes_test_jacobian` on the assembled system (the mechanics counterpart is jacobian.yaml).
# A rotation gives every direction of v and speeds from 0 (at the centre) to above the floor.
name: test-supg-jacobian
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [8, 8]}
bodies:
  - disc: {center: [0.5, 0.65], radius: 0.2}
phase_field:
  width_cells: 1.5
  relaxation: {mobility: 1.0, epsilon: auto}
velocity:
  rotation: {center: [0.45, 0.5], omega: 3.0}
stabilization: supg
time: {t_end: 0.2, dt: 0.05, adaptive: false}
output: {fields: false}
petsc:
  ksp_type: gmres
  pc_type: bjacobi
  sub_pc_type: lu
  ksp_rtol: 1.0e-12
