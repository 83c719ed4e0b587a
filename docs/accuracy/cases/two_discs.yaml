# Not a shipped case: a scene of docs/accuracy.md, 'The stiff beam: what sets its step' (issue 13).
name: two-discs
domain: {lower: [0.0, 0.0], upper: [1.0, 0.6]}
mesh:
  cells: [20, 12]
  adapt: {levels: 2, buffer: 5}
bodies:
  - disc: {center: [0.3, 0.25], radius: 0.1}
  - disc: {center: [0.7, 0.35], radius: 0.12}
phase_field: {width_cells: 1.5}
material: {shear: 5.0e4, bulk: 5.0e6, density: 1000.0}
background: {viscosity: 1.0}
gravity: [0.0, -9.81]
contact: {distance: 0.05, stiffness: 1.0e5}
points:
  - {name: c1, at: [0.3, 0.25]}
  - {name: c2, at: [0.7, 0.35]}
time: {t_end: 0.25, dt: 1.0e-3}
output: {interval: 0.05}
