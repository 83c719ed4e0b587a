# Issue 13's slowly stretched bar (docs/accuracy.md, "The slowly stretched bar"): G = 1 Pa, κ = 100 Pa,
# ρ = 1 kg/m³, drive at 0.1 m/s on its material, to t = 2 s; h = 1/32 here (96×32: 1/64).
# Run by scripts/slow_bar.sh.
name: slow-bar
domain: {lower: [0.0, 0.0], upper: [1.5, 0.5]}
mesh: {cells: [48, 16]}
bodies:
  - rectangle: {lower: [-0.05, 0.2], upper: [1.0, 0.3]}
phase_field: {width_cells: 1.0}
material: {shear: 1.0, bulk: 100.0, density: 1.0}
background: {viscosity: 1.0e-2}
drives:
  - region: {lower: [0.9, 0.15], upper: [1.1, 0.35]}
    velocity: [0.1, 0.0]
points:
  - {name: a, at: [0.3, 0.25]}
  - {name: b, at: [0.6, 0.25]}
  - {name: top, at: [0.45, 0.275]}
  - {name: bottom, at: [0.45, 0.225]}
  - {name: stop, at: [0.45, 0.2999]}
  - {name: sbot, at: [0.45, 0.2001]}
time: {t_end: 2.0, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-4}
output: {fields: false}
petsc:
  snes_rtol: 1.0e-8
