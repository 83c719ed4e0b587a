# The manufactured solution `bump` of mms_space.yaml on a fixed non-conforming quadtree (issue
# 12; tests/convergence.rs): the base grid `mesh.cells` with two rectangles refined once, so
# that hanging vertices sit on x- and y-edges. φ stays in (0.2, 0.8), so the interface band is
# off (`interface: false`) and the mesh never changes after t = 0. The region corners lie on
# multiples of 1/8: every base grid of the test's ladder (8², 16², 32²) is refined on the same
# two rectangles, so the meshes are non-conforming with the same geometry of refinement.
name: mms-tree
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh:
  cells: [8, 8]
  adapt:
    levels: 1
    interface: false
    regions:
      - {lower: [0.25, 0.125], upper: [0.625, 0.5], level: 1}
      - {lower: [0.5, 0.625], upper: [0.875, 1.0], level: 1}
bodies: []
phase_field:
  width: 0.1
  heaviside: {width: 0.25}
  relaxation: {mobility: 1.0, epsilon: 0.1}
material: {shear: 1.0, bulk: 10.0, density: 1.0}
background: {density: 0.5, viscosity: 0.05}
gravity: [0.0, -1.0]
# SUPG is off: the manufactured source is not part of its strong residual.
stabilization: none
mms: {solution: bump, phase_amplitude: 0.3, displacement_amplitude: 0.08, velocity_amplitude: 0.2, frequency: 6.283185307179586}
time: {t_end: 0.1, dt: 0.02, adaptive: false}
output: {fields: false}
petsc:
  ksp_type: preonly
  pc_type: lu
  snes_rtol: 1.0e-12
  snes_atol: 1.0e-12
