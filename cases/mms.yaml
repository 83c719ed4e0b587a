# Method of manufactured solutions (formulation §9 "Convergence"; tests/convergence.rs): the
# full coupled system (φ, v, ξ and the density field ρ) with the source terms that make the
# `bump` family exact: φ = ½ + 0.3 cos πx cos πy (2 + sin ωt)/3, so H(φ) varies everywhere,
# a smooth displacement x − ξ of amplitude 0.08 (det ∇ξ ≥ 0.5) and a velocity of amplitude
# 0.2 m/s that vanishes on the walls; every effect of the solid residual is on. The sources
# come from scripts/mms_generate.py (sympy). At the end the L2 and H1 errors of every field are
# printed and written to summary.json ("mms"). Refine with --set mesh.cells=[64,64] (and halve
# time.dt): the L2 errors drop by 4, the H1 errors by 2. About 30 s with `mpirun -n 1`.
name: mms
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [32, 32]}
bodies: []                       # not used: the exact φ is the initial phase field
phase_field:
  width: 0.1
  heaviside: {width: 0.25}       # keeps H(φ) ≥ 0.047 > 2 H_tol: the stress ramp stays inactive
  relaxation: {mobility: 1.0, epsilon: 0.1}
material: {shear: 1.0, bulk: 10.0, density: 1.0}
background: {density: 0.5, viscosity: 0.05}
gravity: [0.0, -1.0]
solver: {density: field}
# SUPG is off: the manufactured source is not part of its strong residual.
stabilization: none
mms: {solution: bump, phase_amplitude: 0.3, displacement_amplitude: 0.08, velocity_amplitude: 0.2, frequency: 6.283185307179586}
time: {t_end: 0.25, dt: 0.005, adaptive: false}
output: {interval: 0.05}
petsc:
  ksp_type: preonly
  pc_type: lu
  pc_factor_mat_solver_type: mumps
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
# Measured on 2 ranks (2026-12-20): 50 steps, 4.2 s; the errors are those of cases/README.md.
expect:
  - {quantity: steps, value: 50, tolerance: 0}
  - {quantity: mms.phi.l2, value: 2.160e-4, tolerance: 2.0e-6}
  - {quantity: mms.phi.h1, value: 1.889e-2, tolerance: 2.0e-4}
  - {quantity: mms.v.l2, value: 4.216e-4, tolerance: 4.0e-6}
  - {quantity: mms.v.h1, value: 3.696e-2, tolerance: 4.0e-4}
  - {quantity: mms.xi.l2, value: 4.678e-5, tolerance: 5.0e-7}
  - {quantity: mms.xi.h1, value: 4.782e-3, tolerance: 5.0e-5}
  - {quantity: mms.rho.l2, value: 1.772e-4, tolerance: 2.0e-6}
  - {quantity: mms.rho.h1, value: 1.929e-2, tolerance: 2.0e-4}
