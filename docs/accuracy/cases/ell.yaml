# Not a shipped case: a scene of docs/accuracy.md, 'The stiff beam: what sets its step' (issue 13).
name: ell
domain: {lower: [0.0, 0.0], upper: [1.0, 0.5]}
mesh: {cells: [60, 30]}
bodies:
  - rectangle: {lower: [-0.05, 0.3], upper: [0.6, 0.38]}
  - rectangle: {lower: [0.52, 0.15], upper: [0.6, 0.38]}
phase_field: {width_cells: 1.0}
material: {shear: 1.0e5, bulk: 1.0e7, density: 1000.0}
background: {viscosity: 1.0e-2}
gravity: [0.0, -9.81]
points:
  - {name: tip, at: [0.56, 0.17]}
time: {t_end: 0.2, dt: 1.0e-3}
output: {interval: 0.05}
