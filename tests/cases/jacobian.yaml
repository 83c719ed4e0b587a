# Every mechanics effect at once on a small mesh, for `-snes_test_jacobian` on the assembled
# system (tests/solid.rs). A moderate κ/G keeps the finite-difference Jacobian accurate.
name: jacobian
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [8, 8]}
bodies:
  - disc: {center: [0.5, 0.5], radius: 0.3}
phase_field:
  width_cells: 1.5
  relaxation: {mobility: 1.0, epsilon: auto}
material: {shear: 1.0, bulk: 10.0, density: 1.0}
background: {density: 0.1, viscosity: 0.05, interface_viscosity: 0.5}
gravity: [0.3, -1.0]
# a range that ends at the disc's edge (0.2 m from every wall), so its diffuse interface reaches in
contact: {distance: 0.2, stiffness: 2.0}
drives:
  - region: {lower: [0.6, 0.3], upper: [0.9, 0.7]}
    velocity: [0.2, 0.1]
    relaxation_time: 0.05
solver: {background_map: diffuse}
time: {t_end: 0.2, dt: 0.05, adaptive: false}
output: {fields: false}
petsc:
  ksp_type: preonly
  pc_type: lu
