# Adaptive variant of beam_gravity.yaml (same scene, same finest cell).
# Paper §3.2, Fig. 6: a beam clamped at both walls (it extends past them) sagging under its own
# weight. Expected: zero slope at the walls and mid-span, maximum deflection at mid-span. Without
# dissipation the mid-span oscillates about the Euler–Bernoulli + Timoshenko deflection δ of
# formulation §9 with amplitude δ (first maximum 2δ). Here: L = 1, t = 0.1, G = 2e6, κ = 2e8,
# ρ = 1000, g = 9.81 → δ = 4.61e-3 m (δ/t = 0.046, small-deflection regime; shear term 3.6 %).
name: beam-gravity-adapt
domain: {lower: [0.0, 0.0], upper: [1.0, 0.3]}
# The adaptive variant (issue 12): a 50 × 15 base refined 1 level around the interface and through the beam (`interior_level`: bending needs cells through the thickness), so the beam and its band have the uniform case's 1/100 cells and the background 1/50.
mesh:
  cells: [50, 15]
  adapt: {levels: 1, buffer: 2, interior_level: 1}
bodies:
  - rectangle: {lower: [-0.05, 0.1], upper: [1.05, 0.2]}
phase_field: {width_cells: 1.0}
material: {shear: 2.0e6, bulk: 2.0e8, density: 1000.0}
background: {viscosity: 1.0e-3}
gravity: [0.0, -9.81]
points:
  - {name: mid, at: [0.5, 0.15]}
# The velocity's error weighed by density (time.velocity_error_by_density, formulation §5):
# the beam's motion sets the step, not the interface's light nodes (docs/accuracy.md, "The
# stiff beam: what sets its step"): 6.4x fewer steps, the same deflection to 0.08 %.
time: {t_end: 0.25, dt: 2.0e-4, rtol: 1.0e-4, atol: 1.0e-5, velocity_error_by_density: true}
output: {interval: 0.01}
solver: {background_map: transport}
# The linear solver is rmt-petsc's default for a solid case that names none (README, `petsc`:
# GMRES on MUMPS's LU, lagged over 4 Newton iterations, rebuilt at each step's first).
petsc:
  snes_rtol: 1.0e-9
# Measured on 2 ranks (2026-12-23): 320 steps (43 rejected), 58 s; the lowest mid-span point
# 0.1412264 m, as the uniform case's (2026-12-21, velocity error on plain atol: 2054 steps,
# 240 s, against the uniform case's 2016 steps, 513 s).
expect:
  - {quantity: t_final, value: 0.25, tolerance: 1.0e-9}
  - {quantity: min(mid_y), value: 0.141226, tolerance: 2.0e-4}        # 0.15 - 8.774e-3
  - {quantity: max(mass_drift), min: 0.0, max: 0.002}                 # measured 0.00156
  - {quantity: min(J_min), min: 0.9995, max: 1.0}                     # measured 0.99968
  - {quantity: max(J_max), min: 1.0, max: 1.0005}                     # measured 1.00033
