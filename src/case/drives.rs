//! `drives:`: material drives on reference-coordinate regions.

use super::*;

/// Default width of a drive's smoothed indicator, in cells of the finest mesh.
pub const DEFAULT_DRIVE_SMOOTHING: f64 = 2.0;

/// The slip `s` that [`holding_relaxation_time`] aims at (formulation §4.6): the driven material
/// lags its drive by about `s σ / E'` of its speed when it transmits a stress σ, so by about 1 %
/// of the strain of the solid it stretches.
pub const DRIVE_SLIP_TARGET: f64 = 1e-2;

/// Default `drives[i].relaxation_time`: the time a pressure wave takes to cross one cell,
/// `h / c_p` with `c_p = √((κ + 4G/3)/ρ_s)`. Only if the material or mesh cannot be read:
/// min(this × `time.dt`, [`DRIVE_RELAXATION_T_END_FRACTION`] × `time.t_end`).
pub const DRIVE_RELAXATION_DT_FACTOR: f64 = 10.0;

/// See [`DRIVE_RELAXATION_DT_FACTOR`].
pub const DRIVE_RELAXATION_T_END_FRACTION: f64 = 1e-2;

/// Placeholder for an absent `relaxation_time` until [`resolve_relaxation_times`] resolves it
/// (the case tree rejects non-finite numbers, so no case file can give it).
pub(super) fn unresolved_relaxation_time() -> f64 {
    f64::NAN
}

/// The plane-strain Young's modulus `E' = 4G(3κ + G)/(3κ + 4G)` (= E/(1 − ν²); 4G when κ ≫ G).
fn plane_strain_modulus(m: &Material) -> f64 {
    4.0 * m.shear * (3.0 * m.bulk + m.shear) / (3.0 * m.bulk + 4.0 * m.shear)
}

/// The `τ_d` that holds a drive (formulation §4.6): `τ_d = s ρ_s L_d v_ref / E'`, with `s` =
/// [`DRIVE_SLIP_TARGET`], `L_d` the driven material's length along `v_d` (the region's overlap
/// with the bodies' bounding boxes; the shorter side for a drive at rest) and `v_ref = |v_d|`,
/// or `L_d / t_a` for a drive at rest, `t_a` the time it acts (its release, or `t_end`). A
/// transmitted stress σ then makes the material lag by `σ τ_d / (ρ_s L_d) = s (σ / E') v_ref`:
/// 1 % of the drive's speed per unit strain, or, held at rest, a creep of 1 % of `L_d` per unit
/// strain over `t_a`. It depends on the scene, not the mesh. It is not the default: on the
/// 32² hard discs it gave J errors of 4–9 % and an incompressible disc failed at its release
/// (formulation §4.6); the clamped bars set it. `None` if it cannot be formed.
pub fn holding_relaxation_time(drive: &Drive, bodies: &[Body], m: &Material, t_end: f64) -> Option<f64> {
    let (lo, hi) = (drive.region.lower, drive.region.upper);
    let mut overlap = [0.0f64; 2];
    for (bl, bu) in bodies.iter().filter(|b| b.overlaps_box(lo, hi)).map(Body::bounding_box) {
        for k in 0..2 {
            overlap[k] = overlap[k].max(hi[k].min(bu[k]) - lo[k].max(bl[k]));
        }
    }
    let [vx, vy] = drive.velocity;
    let speed = vx.hypot(vy);
    let (length, v_ref) = if speed > 0.0 {
        ((vx.abs() * overlap[0] + vy.abs() * overlap[1]) / speed, speed)
    } else {
        let length = overlap[0].min(overlap[1]);
        (length, length / drive.release.map_or(t_end, |t| t.min(t_end)))
    };
    let tau = DRIVE_SLIP_TARGET * m.density * length * v_ref / plane_strain_modulus(m);
    (tau.is_finite() && tau > 0.0).then_some(tau)
}

/// Sets every drive's absent `relaxation_time` to `h / c_p` on the finest cell, or, if that
/// cannot be formed, to the fallback of [`DRIVE_RELAXATION_DT_FACTOR`].
pub(super) fn resolve_relaxation_times(case: &mut Case) {
    let fallback =
        (DRIVE_RELAXATION_DT_FACTOR * case.time.dt).min(DRIVE_RELAXATION_T_END_FRACTION * case.time.t_end);
    let h = case.min_cell_size();
    let tau = case.material.as_ref().map(|m| h / pressure_wave_speed(m));
    let tau = tau.filter(|t| t.is_finite() && *t > 0.0).unwrap_or(fallback);
    for d in case.drives.iter_mut().filter(|d| d.relaxation_time.is_nan()) {
        d.relaxation_time = tau;
    }
}

/// `c_p = √((κ + 4G/3)/ρ_s)`.
fn pressure_wave_speed(m: &Material) -> f64 {
    ((m.bulk + 4.0 * m.shear / 3.0) / m.density).sqrt()
}

fn default_drive_smoothing() -> f64 {
    DEFAULT_DRIVE_SMOOTHING
}

/// An axis-aligned rectangle [lower, upper].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower-left corner, in m. Required; finite.
    pub lower: [f64; 2],
    /// Upper-right corner, in m. Required; finite and > `lower` componentwise.
    pub upper: [f64; 2],
}

/// A material drive (formulation §4.6): the penalty force
/// f_drive = −β H(φ) χ_R(ξ) (v − v_drive), β = ρ_s / τ_drive, on the material that started in
/// `region`; it moves with the material because χ_R is evaluated at ξ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// The driven material: a rectangle in reference coordinates, in m. Required; finite,
    /// `upper` > `lower`, and it must overlap a body.
    pub region: Region,
    /// Drive velocity v_drive, in m/s. Required; finite.
    pub velocity: [f64; 2],
    /// Time t_release, in s, after which the drive is off. Optional (null: never released);
    /// finite and > 0.
    #[serde(default)]
    pub release: Option<f64>,
    /// Relaxation time τ_drive, in s (penalty β = ρ_s / τ_drive): the material lags the drive
    /// by `σ τ_drive / (ρ_s L_d)` under a transmitted stress σ. Default (absent or null): one
    /// pressure-wave transit of the finest cell, h / √((κ + 4G/3)/ρ_s), a compliant drive;
    /// [`holding_relaxation_time`] holds it (1 % slip per unit strain). Finite and > 0.
    #[serde(default = "unresolved_relaxation_time")]
    pub relaxation_time: f64,
    /// Width of the smoothed indicator χ_R, in cells of the finest mesh. Default: 2.0; finite
    /// and > 0.
    #[serde(default = "default_drive_smoothing")]
    pub smoothing: f64,
}

impl Drive {
    /// Checks the region (and that it overlaps a body), the velocity, `release`,
    /// `relaxation_time` and `smoothing`. `key` is e.g. `drives[0]`.
    pub fn validate(&self, key: &str, bodies: &[Body]) -> Result<(), CaseError> {
        let r = &self.region;
        let rk = format!("{key}.region");
        check_finite_pt(&format!("{rk}.lower"), r.lower)?;
        check_finite_pt(&format!("{rk}.upper"), r.upper)?;
        check_above(&format!("{rk}.upper"), r.upper, &format!("{rk}.lower"), r.lower)?;
        if !bodies.iter().any(|b| b.overlaps_box(r.lower, r.upper)) {
            return Err(CaseError::new(
                rk,
                format!(
                    "the rectangle from {} to {} (reference coordinates) does not overlap any \
                     body; the drive would act on nothing",
                    fmt_pt(r.lower),
                    fmt_pt(r.upper)
                ),
            ));
        }
        check_finite_pt(&format!("{key}.velocity"), self.velocity)?;
        if let Some(t) = self.release {
            check_positive(&format!("{key}.release"), t)?;
        }
        check_positive(&format!("{key}.relaxation_time"), self.relaxation_time)?;
        check_positive(&format!("{key}.smoothing"), self.smoothing)
    }
}

/// A slip (relative to the drive's speed) above which a run warns that its drive did not hold
/// its material (README, "The drive slips").
pub const DRIVE_SLIP_WARNING: f64 = 0.05;

/// How well a drive held its material, at the last step it acted on it (the run's last, or the
/// last before its release): the material's mean velocity (`drive<i>_vx`, `drive<i>_vy`)
/// against the drive's, and the slip `|v_d − v̄| / |v_d|` (formulation §4.6: `F τ / (ρ_s ∫ H χ)`
/// over `|v_d|` for a transmitted force F; `None` for a drive at rest).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriveHeld {
    pub drive: usize,
    pub t: f64,
    pub velocity: [f64; 2],
    pub material_velocity: [f64; 2],
    pub slip: Option<f64>,
}

impl DriveHeld {
    /// The warning a run prints when the slip exceeds [`DRIVE_SLIP_WARNING`], with the
    /// `holding` τ ([`holding_relaxation_time`]) when there is one.
    pub fn warning(&self, relaxation_time: f64, holding: Option<f64>) -> Option<String> {
        let slip = self.slip.filter(|s| *s > DRIVE_SLIP_WARNING)?;
        let [vx, vy] = self.velocity;
        let [mx, my] = self.material_velocity;
        let hint = holding
            .filter(|t| *t < relaxation_time)
            .map(|t| format!("; relaxation_time: {t:.2e} would hold it to about 1 % per unit strain"))
            .unwrap_or_default();
        Some(format!(
            "drives[{}] held its material at ({mx:.4}, {my:.4}) m/s at t = {:.4} s against its velocity \
             ({vx}, {vy}) m/s: {:.0} % slip, proportional to its relaxation_time ({relaxation_time:.3e} s{hint}; \
             README, \"The drive slips\")",
            self.drive,
            self.t,
            100.0 * slip
        ))
    }
}

/// [`DriveHeld`] for each drive whose columns the diagnostics have (`header`, `rows`: a run's
/// diagnostics.csv, missing values NaN); a drive with no row at or before its release is left out.
pub fn drives_held(drives: &[Drive], header: &[String], rows: &[Vec<f64>]) -> Vec<DriveHeld> {
    let col = |n: &str| header.iter().position(|h| h == n);
    let Some(it) = col("t") else { return vec![] };
    drives
        .iter()
        .enumerate()
        .filter_map(|(i, d)| {
            let (ix, iy) = (col(&format!("drive{i}_vx"))?, col(&format!("drive{i}_vy"))?);
            let row = rows
                .iter()
                .rev()
                .filter(|r| d.release.is_none_or(|tr| r[it] <= tr))
                .find(|r| r[ix].is_finite() && r[iy].is_finite())?;
            let m = [row[ix], row[iy]];
            let speed = d.velocity[0].hypot(d.velocity[1]);
            let slip = (speed > 0.0).then(|| (d.velocity[0] - m[0]).hypot(d.velocity[1] - m[1]) / speed);
            Some(DriveHeld { drive: i, t: row[it], velocity: d.velocity, material_velocity: m, slip })
        })
        .collect()
}

#[cfg(test)]
mod holding_tests {
    use super::*;

    fn bar() -> (Vec<Body>, Material) {
        let bar = Body::Rectangle { lower: [-0.1, 0.2], upper: [1.0, 0.4] };
        (vec![bar], Material { shear: 1e4, bulk: 1e6, density: 1000.0 })
    }

    #[test]
    fn the_holding_tau_slips_one_percent_per_unit_strain_of_the_driven_solid() {
        let (bodies, m) = bar();
        let mut d = Drive {
            region: Region { lower: [0.85, 0.1], upper: [1.1, 0.5] },
            velocity: [0.1, 0.0],
            release: None,
            relaxation_time: f64::NAN,
            smoothing: 2.0,
        };
        // E' = 4G(3κ + G)/(3κ + 4G): 4G incompressible, E/(1 − ν²) in general
        let e = plane_strain_modulus(&m);
        let (young, nu) = (
            9.0 * m.bulk * m.shear / (3.0 * m.bulk + m.shear),
            (3.0 * m.bulk - 2.0 * m.shear) / (6.0 * m.bulk + 2.0 * m.shear),
        );
        assert!((e / (young / (1.0 - nu * nu)) - 1.0).abs() < 1e-12);
        let tau = holding_relaxation_time(&d, &bodies, &m, 5.0).unwrap();
        // the driven length is the region's overlap with the bar along v_d: 1.0 − 0.85 m
        let length = 0.15;
        // a stress σ = E' ε through the bar's section makes the material lag by σ τ / (ρ_s L_d)
        let strain = 0.4;
        let slip = e * strain * tau / (m.density * length) / 0.1;
        assert!((slip / (DRIVE_SLIP_TARGET * strain) - 1.0).abs() < 1e-12, "slip {slip}");
        // the speed sets it, not its direction or the time
        d.velocity = [0.0, -0.1];
        d.region = Region { lower: [0.0, 0.25], upper: [0.5, 0.35] };
        let across = holding_relaxation_time(&d, &bodies, &m, 1.0).unwrap();
        assert!((across / tau - 0.1 / 0.15).abs() < 1e-12, "{across} against {tau}");
        // held at rest: the creep over the time it acts (release before t_end) is 1 % of L_d
        d.velocity = [0.0, 0.0];
        d.release = Some(2.0);
        let held = holding_relaxation_time(&d, &bodies, &m, 5.0).unwrap();
        let v_ref = 0.1 / 2.0;
        assert!((held / (DRIVE_SLIP_TARGET * m.density * 0.1 * v_ref / e) - 1.0).abs() < 1e-12);
        // no overlap: no default (validation names the region)
        d.region = Region { lower: [1.5, 0.0], upper: [1.6, 0.1] };
        assert_eq!(holding_relaxation_time(&d, &bodies, &m, 5.0), None);
    }
}

#[cfg(test)]
mod held_tests {
    use super::*;

    fn drive(velocity: [f64; 2], release: Option<f64>) -> Drive {
        Drive {
            region: Region { lower: [0.0, 0.0], upper: [1.0, 1.0] },
            velocity,
            release,
            relaxation_time: 1e-3,
            smoothing: 2.0,
        }
    }

    #[test]
    fn the_slip_is_read_where_the_drive_last_acted() {
        let header: Vec<String> = ["step", "t", "drive0_vx", "drive0_vy", "drive1_vx", "drive1_vy"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let rows = vec![
            vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            vec![1.0, 0.1, 0.09, 0.0, -0.2, 0.0],
            vec![2.0, 0.2, 0.06, 0.0, 0.0, 0.0],
        ];
        // drive 0 runs to the end; drive 1 is released at 0.15 s; drive 2 has no columns
        let ds = [drive([0.1, 0.0], None), drive([-0.2, 0.0], Some(0.15)), drive([1.0, 0.0], None)];
        let held = drives_held(&ds, &header, &rows);
        assert_eq!(held.len(), 2);
        assert_eq!((held[0].t, held[0].material_velocity), (0.2, [0.06, 0.0]));
        assert!((held[0].slip.unwrap() - 0.4).abs() < 1e-12);
        assert_eq!((held[1].t, held[1].slip), (0.1, Some(0.0)));
        let w = held[0].warning(6.28e-4, None).expect("a 40 % slip warns");
        assert!(w.contains("drives[0]") && w.contains("40 % slip") && w.contains("6.280e-4"), "{w}");
        assert!(!w.contains("would hold"), "{w}");
        // it names the τ that would hold the drive, when that is shorter
        let w = held[0].warning(6.28e-4, Some(3.8e-6)).unwrap();
        assert!(w.contains("relaxation_time: 3.80e-6 would hold it"), "{w}");
        assert!(!held[0].warning(6.28e-4, Some(1e-3)).unwrap().contains("would hold"));
        assert!(held[1].warning(6.28e-4, None).is_none());
        // a drive at rest has no relative slip, and no warning
        let rest = drives_held(&[drive([0.0, 0.0], None)], &header, &rows);
        assert_eq!(rest[0].slip, None);
        assert!(rest[0].warning(1e-3, Some(1e-6)).is_none());
    }
}
