//! Tests of whole cases: parsing, defaults of both problems, the choice of problem.

use super::*;
use crate::case::test_cases::*;
use std::path::PathBuf;

#[test]
fn valid_case_parses_and_resolves_defaults() {
    let c = parse(VALID, "ignored", &[]).unwrap();
    assert_eq!(c.name, "translate-disc");
    assert_eq!(c.domain.upper, [1.0, 1.0]);
    assert_eq!(c.mesh.cells, [32, 32]);
    assert_eq!(c.mesh.element, Element::Quad);
    assert_eq!(c.mesh.refine, 1);
    assert_eq!(c.bodies.len(), 2);
    assert_eq!(c.bodies[0], Body::Disc { center: [0.3, 0.5], radius: 0.15 });
    assert_eq!(c.phase_field.width_cells, Some(1.5));
    assert_eq!(c.phase_field.width, None);
    assert_eq!(c.velocity, Some(Velocity::Uniform([0.2, 0.0])));
    assert_eq!(c.time.dt_min, 1e-7);
    assert_eq!(c.time.dt_max, None);
    assert_eq!(c.time.interface_courant, Some(0.1));
    assert!(c.time.velocity_error_by_density);
    assert_eq!(c.time.atol, 1e-4);
    assert_eq!(c.output.dir, PathBuf::from("out/translate-disc"));
    assert!((c.output.interval - 0.1).abs() < 1e-15);
    assert!(c.output.fields);
    assert_eq!(
        c.petsc.0,
        vec![
            ("-ksp_type".to_string(), "preonly".to_string()),
            ("-pc_type".to_string(), "lu".to_string()),
            ("-snes_rtol".to_string(), "1e-8".to_string()),
            ("-snes_monitor".to_string(), "".to_string()),
            ("-ts_adapt_monitor".to_string(), "".to_string()),
            ("-snes_max_it".to_string(), "20".to_string()),
            ("-ts_exact_final_time".to_string(), "true".to_string()),
        ]
    );
    assert_eq!(c.petsc.get("pc_type"), Some("lu"));
    assert_eq!(&c.petsc.args()[..4], &["-ksp_type", "preonly", "-pc_type", "lu"]);
    let h = c.cell_size();
    assert!((h[0] - 1.0 / 64.0).abs() < 1e-15 && (h[1] - 1.0 / 64.0).abs() < 1e-15);
    assert!((c.interface_width() - 1.5 / 64.0).abs() < 1e-15);
    // φ₀ is 1 deep inside, ½ on the boundary, 0 far outside.
    assert!(c.initial_phase([0.3, 0.5]) > 0.999);
    assert!((c.initial_phase([0.45, 0.5]) - 0.5).abs() < 1e-12);
    assert!(c.initial_phase([0.9, 0.9]) < 1e-6);
    assert!(c.signed_distance([0.25, 0.2]) < 0.0);
}

#[test]
fn minimal_case_fills_all_defaults() {
    let c = parse(MINIMAL, "spin", &[]).unwrap();
    assert_eq!(c.name, "spin");
    assert_eq!(c.mesh.element, Element::Quad);
    assert_eq!(c.mesh.refine, 0);
    assert_eq!(c.phase_field, PhaseField::default());
    assert!(c.time.adaptive);
    assert_eq!(c.time.dt_min, 2e-7);
    assert_eq!(c.time.rtol, 1e-4);
    assert_eq!(c.time.max_steps, 1_000_000);
    assert_eq!(c.output.dir, PathBuf::from("out/spin"));
    assert_eq!(c.output.interval, 0.2);
    assert!(c.output.fields);
    assert!(c.petsc.is_empty());
    assert_eq!(c.cell_size(), [0.1, 0.1]);
    assert!((c.interface_width() - 0.1).abs() < 1e-15);
    let v = c.velocity.as_ref().unwrap().field().at([1.0, 1.5]);
    assert_eq!(v, [-1.0, 0.0]); // counter-clockwise
                                // Width in metres instead.
    let c = parse(MINIMAL, "spin", &s(&["phase_field.width=0.07"])).unwrap();
    assert_eq!(c.phase_field.width, Some(0.07));
    assert_eq!(c.phase_field.width_cells, None);
    assert_eq!(c.interface_width(), 0.07);
    // Tagged enum form is accepted too.
    let tagged = MINIMAL.replace("{disc: {center", "!disc {center");
    let tagged = tagged.replace("radius: 0.2}}]", "radius: 0.2}]");
    assert_eq!(parse(&tagged, "spin", &[]).unwrap().bodies, c.bodies);
}

#[test]
fn mechanics_case_parses_and_resolves_defaults() {
    let c = parse(MECH, "ignored", &[]).unwrap();
    assert!(c.is_mechanics());
    assert_eq!(c.velocity, None);
    assert_eq!(c.material, Some(Material { shear: 1e4, bulk: 1e6, density: 1000.0 }));
    // μ_i at its default: 2e-3 √(ρ_s G) h (formulation §4.3)
    let mu_star = (1000.0f64 * 1e4).sqrt() * c.min_cell_size();
    assert_eq!(
        c.background,
        Background {
            density: 1.0,
            viscosity: 2e-3,
            bulk_viscosity: 0.0,
            interface_viscosity: round_sig(2e-3 * mu_star, 3)
        }
    );
    assert_eq!(c.background_density(), Some(1.0));
    assert_eq!(c.background_viscosity(), Some(2e-3));
    assert_eq!(c.gravity, Some([0.0, -9.81]));
    assert_eq!(c.phase_field.heaviside, Heaviside::default());
    assert_eq!(c.phase_field.relaxation, Some(Relaxation { mobility: 2.0, epsilon: Epsilon::Auto }));
    assert_eq!(c.epsilon(), Some(c.interface_width()));
    assert!((c.interface_width() - 1.5 * 0.025).abs() < 1e-15);
    assert_eq!(c.phase_field.solid_threshold, 1e-3);
    assert_eq!(c.drives.len(), 2);
    assert_eq!(
        c.drives[0],
        Drive {
            region: Region { lower: [0.8, 0.4], upper: [1.0, 0.6] },
            velocity: [0.1, 0.0],
            release: Some(0.5),
            // one pressure-wave transit of a cell: h / √((κ + 4G/3)/ρ_s)
            relaxation_time: c.drives[0].relaxation_time,
            smoothing: 2.0,
        }
    );
    let tau = 0.025 / ((1e6 + 4.0 * 1e4 / 3.0) / 1000.0f64).sqrt();
    assert!((c.drives[0].relaxation_time - tau).abs() <= 1e-12 * tau);
    assert_eq!(c.drives[1].release, None);
    assert_eq!(c.drives[1].relaxation_time, 1e-4);
    assert_eq!(c.drives[1].smoothing, 3.0);
    assert_eq!(
        c.points,
        vec![
            Point { name: "tip".into(), at: [0.95, 0.5] },
            Point { name: "disc_centre".into(), at: [0.6, 0.8] },
        ]
    );
    assert_eq!(
        c.solver,
        Solver {
            volumetric: Volumetric::Full,
            convection: false,
            density: DensityMode::Pointwise,
            background_map: BackgroundMap::Transport,
            background_map_diffusion: 1.0,
            method: Method::Eulerian,
            wall_values: WallValues::Galerkin,
            refresh_preconditioner: true,
            reuse_jacobian: true,
            rebuild_by_cost: true,
            preconditioning_matrix: PreconditioningMatrix::Auto,
        }
    );
    let h = c.phase_field.heaviside.to_physics();
    assert_eq!(h.value(0.0), 0.0);
    assert_eq!(h.value(1.0), 1.0);

    // Everything at its default.
    let c = parse(MECH_MINIMAL, "drop", &[]).unwrap();
    assert!(c.is_mechanics());
    assert_eq!(c.phase_field, PhaseField::default());
    assert_eq!(c.phase_field.heaviside.kind, HeavisideKind::Rescaled);
    assert_eq!((c.phase_field.heaviside.center, c.phase_field.heaviside.width), (0.5, 0.1));
    assert_eq!(c.epsilon(), None);
    // Both viscosities scale with the solid's cell viscosity μ* = √(ρ_s G) h (formulation §4.1).
    let mu_star = cell_viscosity(&c).unwrap();
    let m = c.material.clone().unwrap();
    let h = c.min_cell_size();
    assert!((mu_star - (m.density * m.shear).sqrt() * h).abs() <= 1e-12 * mu_star);
    assert_eq!(
        c.background,
        Background {
            density: 1.0,
            viscosity: round_sig(5e-4 * mu_star, 3),
            bulk_viscosity: 0.0,
            interface_viscosity: round_sig(2e-3 * mu_star, 3)
        }
    );
    // Given, null or on an adapted mesh of the same finest cell.
    let given =
        parse(MECH_MINIMAL, "drop", &s(&["background={viscosity: 0.5, interface_viscosity: 0}"])).unwrap();
    assert_eq!((given.background.viscosity, given.background.interface_viscosity), (0.5, 0.0));
    let null = parse(MECH_MINIMAL, "drop", &s(&["background={viscosity: null, interface_viscosity: null}"]))
        .unwrap();
    assert_eq!(null.background, c.background);
    let n = c.mesh.cells;
    let base = format!("mesh={{cells: [{}, {}], adapt: {{levels: 1}}}}", n[0] / 2, n[1] / 2);
    assert_eq!(parse(MECH_MINIMAL, "drop", &s(&[&base])).unwrap().background, c.background);
    // A finer mesh, a smaller μ*.
    let fine = parse(MECH_MINIMAL, "drop", &s(&["mesh.refine=1"])).unwrap();
    assert!((fine.background.viscosity / c.background.viscosity - 0.5).abs() < 1e-2);
    assert_eq!(c.gravity, None);
    assert!(c.drives.is_empty() && c.points.is_empty());
    assert_eq!(c.solver, Solver::default());
    assert_eq!(c.solver.volumetric, Volumetric::Reduced);
    assert!(c.solver.convection);
    assert_eq!(c.solver.background_map, BackgroundMap::Transport);
    // Defaults that depend on other values, also when given as null.
    let c = parse(
        MECH_MINIMAL,
        "drop",
        &s(&[
            "drives=[{region: {lower: [0.5, 0.5], upper: [1, 1]}, velocity: [0, 1], relaxation_time: null}]",
            "background={density: null, viscosity: 0}",
            "phase_field.relaxation={epsilon: 2.5e-3}",
            "phase_field.heaviside=null",
            "solver=null",
            "points=null",
        ]),
    )
    .unwrap();
    let m = c.material.clone().unwrap();
    let h = c.min_cell_size();
    let tau = h / ((m.bulk + 4.0 * m.shear / 3.0) / m.density).sqrt();
    assert!((c.drives[0].relaxation_time - tau).abs() <= 1e-15 * tau);
    // on an adapted mesh, the finest cell is the base's halved `levels` times (as on the
    // uniform mesh with those cells): the drive holds the material as stiffly on both
    let drive = "drives=[{region: {lower: [0.5, 0.5], upper: [1, 1]}, velocity: [0, 1]}]";
    let uniform = parse(MECH_MINIMAL, "drop", &s(&[drive])).unwrap();
    let n = uniform.mesh.cells;
    let base = format!("mesh={{cells: [{}, {}], adapt: {{levels: 1}}}}", n[0] / 2, n[1] / 2);
    let adapted = parse(MECH_MINIMAL, "drop", &s(&[drive, &base])).unwrap();
    assert_eq!(adapted.cell_size(), uniform.cell_size());
    assert_eq!(adapted.drives[0].relaxation_time, uniform.drives[0].relaxation_time);
    assert_eq!((c.background.density, c.background.viscosity), (1.0, 0.0));
    assert_eq!(c.epsilon(), Some(2.5e-3));
    assert_eq!(c.phase_field.relaxation.as_ref().unwrap().mobility, 1.0);
    assert_eq!(c.phase_field.heaviside, Heaviside::default());
    assert_eq!(c.solver, Solver::default());
    assert!(c.points.is_empty());
    // `velocity: null` is no velocity.
    let c2 = parse(&format!("{MECH_MINIMAL}velocity: null\n"), "drop", &[]).unwrap();
    assert!(c2.is_mechanics());
    // The transport problem has none of it.
    let t = parse(VALID, "t", &[]).unwrap();
    assert!(!t.is_mechanics());
    assert_eq!(t.background_density(), None);
    assert_eq!(t.background_viscosity(), None);
    assert_eq!(t.epsilon(), None);
    assert_eq!(t.material, None);
    assert_eq!(t.background, Background::default());
    assert_eq!(t.solver, Solver::default());
}

#[test]
fn exactly_one_problem() {
    let both = "velocity: `velocity` and `material` are both given; give exactly one: \
                    `velocity:` for the transport problem (a prescribed velocity) or `material:` \
                    for the solid-mechanics problem";
    assert_eq!(err(VALID, &["material={shear: 1, bulk: 100, density: 1}"]), both);
    assert_eq!(err(MECH, &["velocity.uniform=[1, 0]"]), both);
    assert_eq!(err(VALID, &["material=null"]), both);
    // Also for a case built in code.
    let mut c = parse(VALID, "t", &[]).unwrap();
    c.material = parse(MECH, "m", &[]).unwrap().material;
    assert_eq!(c.validate().unwrap_err().to_string(), both);
    let neither = "velocity: neither `velocity` nor `material` is given; give exactly one: \
                       `velocity:` for the transport problem (a prescribed velocity) or \
                       `material:` for the solid-mechanics problem";
    assert_eq!(
        err(&MINIMAL.replace("velocity: {rotation: {center: [1, 0.5], omega: 1}}\n", ""), &[]),
        neither
    );
    assert_eq!(err(VALID, &["velocity=null"]), neither);
    c.material = None;
    c.velocity = None;
    assert_eq!(c.validate().unwrap_err().to_string(), neither);
    // The sections of the solid-mechanics problem are not for the transport problem, even
    // when empty.
    for (set, key) in [
        ("background={viscosity: 1}", "background"),
        ("background=null", "background"),
        ("gravity=[0, -9.81]", "gravity"),
        ("gravity=null", "gravity"),
        ("drives=[]", "drives"),
        ("points=[{name: a, at: [0.3, 0.5]}]", "points"),
        ("solver.convection=false", "solver"),
    ] {
        assert_eq!(
            err(VALID, &[set]),
            format!("{key}: only for the solid-mechanics problem (remove `velocity:` to solve it)"),
            "{set}"
        );
    }
    let mut c = parse(VALID, "t", &[]).unwrap();
    c.gravity = Some([0.0, -1.0]);
    assert_eq!(
        c.validate().unwrap_err().to_string(),
        "gravity: only for the solid-mechanics problem (remove `velocity:` to solve it)"
    );
    c.gravity = None;
    c.solver.density = DensityMode::Field;
    assert_eq!(
        c.validate().unwrap_err().to_string(),
        "solver: only for the solid-mechanics problem (remove `velocity:` to solve it)"
    );
    // Phase-field relaxation is valid for transport too.
    let c = parse(VALID, "t", &s(&["phase_field.relaxation={mobility: 0.5, epsilon: 1e-4}"])).unwrap();
    assert_eq!(c.epsilon(), Some(1e-4));
    let c = parse(VALID, "t", &s(&["phase_field.relaxation={}"])).unwrap();
    assert_eq!(c.phase_field.relaxation, Some(Relaxation::default()));
    assert_eq!(c.epsilon(), Some(c.interface_width()));
    // A misspelt `material` gets its suggestion rather than "neither".
    assert!(
        err(&MECH.replace("material:", "materal:"), &[])
            .starts_with("materal: unknown key `materal`; did you mean `material`? allowed: "),
        "{}",
        err(&MECH.replace("material:", "materal:"), &[])
    );
}
