# Manufactured solution `affine` for the convergence test in time (tests/convergence.rs):
# every field is affine in x, so Q1 represents it exactly and the only error is the time
# integrator's; φ = ½ + 0.3 sin ωt, and the stress, density and Heaviside weights are
# nonlinear in t. φ, v and ξ take the exact values on ∂Ω (the affine v has inflow).
# Fixed step BDF2; the test halves dt.
name: mms-time
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [6, 6]}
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
mms: {solution: affine, phase_amplitude: 0.3, displacement_amplitude: 0.1, velocity_amplitude: 0.2, frequency: 6.283185307179586}
time: {t_end: 0.5, dt: 0.05, adaptive: false}
output: {fields: false}
petsc:
  ksp_type: preonly
  pc_type: lu
  pc_factor_mat_solver_type: mumps
  snes_rtol: 1.0e-13
  snes_atol: 1.0e-13
