# A cantilever under gravity with every background setting at its default (tests/solid.rs): the
# beam leaves the left wall at y ∈ [0.3, 0.38] and ends free at x = 0.7, in a 1 × 0.5 m box; it
# swings down by 0.13 m and back (the Lagrangian solver's first minimum is 0.13331 m below the
# start). With the former defaults (μ_b = 1e-3 Pa·s, no interface viscosity) its map folds in
# the interface's light half at t = 0.059 s; with the new ones (0.373 and 1.49 Pa·s here,
# `rmt-petsc check`) it swings, 8.9 % short at these 4.8 cells through the thickness
# (docs/accuracy.md, "The background's defaults").
name: cantilever
domain: {lower: [0.0, 0.0], upper: [1.0, 0.5]}
mesh: {cells: [60, 30]}
bodies:
  - rectangle: {lower: [-0.05, 0.3], upper: [0.7, 0.38]}
material: {shear: 2.0e6, bulk: 2.0e8, density: 1000.0}
gravity: [0.0, -9.81]
points:
  - {name: tip, at: [0.68, 0.34]}
time: {t_end: 0.25, dt: 1.0e-3}
output: {fields: false}
