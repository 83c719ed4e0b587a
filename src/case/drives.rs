//! `drives:`: material drives on reference-coordinate regions.

use super::*;

/// Default width of a drive's smoothed indicator, in cells of the finest mesh.
pub const DEFAULT_DRIVE_SMOOTHING: f64 = 2.0;

/// Default `drives[i].relaxation_time`: the time a pressure wave takes to cross one cell,
/// `h / c_p` with `c_p = √((κ + 4G/3)/ρ_s)` (so the drive holds the material against any elastic
/// stress the mesh can resolve). Only if the material or mesh cannot be read: min(this ×
/// `time.dt`, [`DRIVE_RELAXATION_T_END_FRACTION`] × `time.t_end`).
pub const DRIVE_RELAXATION_DT_FACTOR: f64 = 10.0;

/// See [`DRIVE_RELAXATION_DT_FACTOR`].
pub const DRIVE_RELAXATION_T_END_FRACTION: f64 = 1e-2;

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
    /// Relaxation time τ_drive, in s (penalty β = ρ_s / τ_drive); should be far shorter than
    /// the scene's time scale. Default (absent or null): one pressure-wave transit of the finest
    /// cell, h / √((κ + 4G/3)/ρ_s); finite and > 0. (Resolved while parsing; the serde default 0 is
    /// only a placeholder.)
    #[serde(default)]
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
    /// The warning a run prints when the slip exceeds [`DRIVE_SLIP_WARNING`].
    pub fn warning(&self, relaxation_time: f64) -> Option<String> {
        let slip = self.slip.filter(|s| *s > DRIVE_SLIP_WARNING)?;
        let [vx, vy] = self.velocity;
        let [mx, my] = self.material_velocity;
        Some(format!(
            "drives[{}] held its material at ({mx:.4}, {my:.4}) m/s at t = {:.4} s against its velocity \
             ({vx}, {vy}) m/s: {:.0} % slip, proportional to its relaxation_time ({relaxation_time:.3e} s; \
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
        let w = held[0].warning(6.28e-4).expect("a 40 % slip warns");
        assert!(w.contains("drives[0]") && w.contains("40 % slip") && w.contains("6.280e-4"), "{w}");
        assert!(held[1].warning(6.28e-4).is_none());
        // a drive at rest has no relative slip, and no warning
        let rest = drives_held(&[drive([0.0, 0.0], None)], &header, &rows);
        assert_eq!(rest[0].slip, None);
        assert!(rest[0].warning(1e-3).is_none());
    }
}
