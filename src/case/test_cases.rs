//! Case texts and helpers shared by the unit tests of the case modules.

use super::*;

pub(super) const VALID: &str = "\
name: translate-disc        # optional; default = file stem of the case file
domain:
  lower: [0.0, 0.0]         # m, box corner
  upper: [1.0, 1.0]
mesh:
  cells: [32, 32]
  element: quad
  refine: 1
bodies:
  - disc: {center: [0.3, 0.5], radius: 0.15}
  - rectangle: {lower: [0.1, 0.1], upper: [0.4, 0.3]}
phase_field:
  width_cells: 1.5
velocity:
  uniform: [0.2, 0.0]
time:
  t_end: 1.0
  dt: 0.01
  adaptive: true
  dt_max: null
  rtol: 1.0e-4
  max_steps: 1000000
output:
  fields: true
petsc:
  ksp_type: preonly
  -pc_type: lu
  snes_rtol: 1e-8
  snes_monitor:
  ts_adapt_monitor: ''
  snes_max_it: 20
  ts_exact_final_time: true
";

pub(super) const MINIMAL: &str = "\
domain: {lower: [0, 0], upper: [2, 1]}
mesh: {cells: [20, 10]}
bodies: [{disc: {center: [0.5, 0.5], radius: 0.2}}]
velocity: {rotation: {center: [1, 0.5], omega: 1}}
time: {t_end: 2, dt: 0.1}
";

pub(super) const MECH: &str = "\
name: stretch-bar
domain: {lower: [0.0, 0.0], upper: [1.2, 1.0]}
mesh: {cells: [24, 20], refine: 1}
bodies:
  - rectangle: {lower: [0.2, 0.4], upper: [1.0, 0.6]}
  - disc: {center: [0.6, 0.8], radius: 0.1}
phase_field:
  width_cells: 1.5
  heaviside: {center: 0.5, width: 0.1, kind: rescaled}
  relaxation: {mobility: 2.0, epsilon: auto}
  solid_threshold: 1.0e-3
material:                 # compressible neo-Hookean
  shear: 1.0e4
  bulk: 1.0e6
  density: 1000.0
background:
  viscosity: 2.0e-3
gravity: [0.0, -9.81]
drives:
  - region: {lower: [0.8, 0.4], upper: [1.0, 0.6]}
    velocity: [0.1, 0.0]
    release: 0.5
  - region: {lower: [0.2, 0.4], upper: [0.3, 0.6]}
    velocity: [0.0, 0.0]
    relaxation_time: 1.0e-4
    smoothing: 3
points:
  - name: tip
    at: [0.95, 0.5]
  - name: disc_centre
    at: [0.6, 0.8]
time:
  t_end: 1.0
  dt: 1.0e-4
solver:
  volumetric: full
  convection: false
output:
  fields: true
petsc:
  snes_rtol: 1e-8
";

pub(super) const MECH_MINIMAL: &str = "\
domain: {lower: [0, 0], upper: [1, 1]}
mesh: {cells: [10, 10]}
bodies: [{disc: {center: [0.5, 0.5], radius: 0.2}}]
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000}
time: {t_end: 2, dt: 0.01}
";

/// The top-level keys, as listed by unknown-key errors.
pub(super) const TOP: &str = "name, domain, mesh, bodies, phase_field, stabilization, velocity, material, \
                       background, gravity, contact, time, drives, points, solver, mms, output, petsc, expect";

pub(super) fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

pub(super) fn err(yaml: &str, sets: &[&str]) -> String {
    match parse(yaml, "test", &s(sets)) {
        Ok(c) => panic!("expected an error, got {c:?}"),
        Err(e) => e.to_string(),
    }
}
