# Hard scene (tests/hard.rs): a soft disc with a sharp interface (1 cell) carried by a drive on
# all of its material across the box at 1 m/s with fixed steps: 13 cells in 0.4 s, a cell Péclet
# number without bound for the pure transport of φ and ξ. The SUPG negative control.
name: hard-carry
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [32, 32]}
bodies:
  - disc: {center: [0.3, 0.5], radius: 0.15}
phase_field: {width_cells: 1.0}
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000.0}
background: {viscosity: 1.0}
drives:
  - region: {lower: [0.1, 0.3], upper: [0.5, 0.7]}
    velocity: [1.0, 0.0]
time: {t_end: 0.4, dt: 5.0e-3, adaptive: false}
output: {fields: false}
petsc: {pc_type: lu}
