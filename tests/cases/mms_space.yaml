# Manufactured solution `bump` for the convergence test in space (tests/convergence.rs):
# φ = ½ + 0.3 cos πx cos πy (2 + sin ωt)/3 (H varies everywhere, from H(0.2) = 0.047 to 0.95),
# a smooth displacement (det ∇ξ ≥ 1 − 2π·0.08 = 0.50) and a velocity that vanishes on the walls,
# every effect of the solid-mechanics residual on (relaxation, SRI, convection, background
# viscosity, gravity). The test refines the mesh with dt ∝ h (BDF2's O(dt²) is then O(h²)).
name: mms-space
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [8, 8]}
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
