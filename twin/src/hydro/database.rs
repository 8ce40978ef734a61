//! The dimensional hydrodynamic database of one buoy: frequency-dependent added mass,
//! radiation damping and wave excitation, infinite-frequency added mass and hydrostatics,
//! with the geometry it was computed for, and its interpolation. Reading one from files is
//! the `load` module.

use std::path::Path;

use nalgebra::{Complex, Matrix3, Vector3};

pub use super::dof::Dof;
use super::error::{HydroError, Result};
use super::memory::{self, ModeTable, RadiationTable};
use super::wamit::{excitation_exponent, hydrostatic_exponent, radiation_exponent, WamitData};

/// Water density and gravity to give the non-dimensional files their dimensions.
#[derive(Debug, Clone, Copy)]
pub struct Dimensions {
    /// ρ.
    pub density_kg_m3: f64,
    /// g; `None` takes the file's own (`.out`, metadata) or 9.81.
    pub gravity_m_s2: Option<f64>,
}

impl Default for Dimensions {
    fn default() -> Self {
        Self {
            density_kg_m3: 1000.0,
            gravity_m_s2: None,
        }
    }
}

/// Dimensional hydrodynamic coefficients of one body, DOF order [surge, heave, pitch].
/// Units follow the DOFs: kg, kg·m, kg·m² for added mass; N·s/m … for damping; N/m and
/// N·m/m (per metre of wave amplitude) for excitation; N/m, N, N·m for hydrostatics.
#[derive(Debug, Clone)]
pub struct HydroDatabase {
    /// Where it came from (file path, or how it was made).
    pub source: String,
    /// Buoy radius, when known.
    pub radius_m: Option<f64>,
    /// Draft, when known.
    pub draft_m: Option<f64>,
    /// Water depth (`f64::INFINITY` for deep water), when known.
    pub depth_m: Option<f64>,
    /// ρ the coefficients are dimensioned with.
    pub density_kg_m3: f64,
    /// g the coefficients are dimensioned with.
    pub gravity_m_s2: f64,
    /// Displaced volume, when known.
    pub displaced_volume_m3: Option<f64>,
    /// Wave frequencies, strictly increasing.
    pub omega_rad_s: Vec<f64>,
    /// A(ω).
    pub added_mass: Vec<Matrix3<f64>>,
    /// B(ω).
    pub damping: Vec<Matrix3<f64>>,
    /// X(ω) per metre of wave amplitude, heading 0°, force = Re(X·A·e^{iωt}).
    pub excitation: Vec<Vector3<Complex<f64>>>,
    /// A(∞).
    pub added_mass_inf: Matrix3<f64>,
    /// Whether A(∞) was estimated (Ogilvie's relation) because the file had none.
    pub added_mass_inf_estimated: bool,
    /// Hydrostatic restoring matrix C.
    pub hydrostatic_stiffness: Matrix3<f64>,
}

/// Coefficients of one mode interpolated at one frequency.
#[derive(Debug, Clone, Copy)]
pub struct ModeCoefficients {
    /// A_ii(ω).
    pub added_mass: f64,
    /// B_ii(ω).
    pub damping: f64,
    /// X_i(ω) per metre of amplitude (WAMIT convention).
    pub excitation: Complex<f64>,
}

impl HydroDatabase {
    /// Gives WAMIT non-dimensional data its dimensions.
    pub fn from_wamit(data: WamitData, dims: Dimensions, source: String) -> Result<Self> {
        let rho = dims.density_kg_m3;
        let g = dims.gravity_m_s2.or(data.gravity_m_s2).unwrap_or(9.81);
        if !(rho > 0.0 && rho.is_finite()) {
            return Err(HydroError::Parameter(format!(
                "water density must be positive, got {rho} kg/m³"
            )));
        }
        let l = data.ulen_m;
        let path = data.files.first().cloned().unwrap_or_default();
        let n = data.omega_rad_s.len();
        if n < 2 {
            return Err(HydroError::invalid(
                &path,
                format!("needs at least two finite frequencies, found {n}"),
            ));
        }
        let scale_rad = |m: &Matrix3<f64>, omega: f64| {
            Matrix3::from_fn(|i, j| {
                m[(i, j)] * rho * omega * l.powi(radiation_exponent(Dof::ALL[i], Dof::ALL[j]))
            })
        };
        let added_mass: Vec<Matrix3<f64>> = data
            .added_mass_bar
            .iter()
            .map(|a| scale_rad(a, 1.0))
            .collect();
        let damping: Vec<Matrix3<f64>> = data
            .damping_bar
            .iter()
            .zip(&data.omega_rad_s)
            .map(|(b, &w)| scale_rad(b, w))
            .collect();
        let excitation = data
            .excitation_bar
            .iter()
            .map(|x| {
                Vector3::from_fn(|i, _| x[i] * (rho * g * l.powi(excitation_exponent(Dof::ALL[i]))))
            })
            .collect();
        let hydrostatic_stiffness = match data.hydrostatic_bar {
            Some(c) => Matrix3::from_fn(|i, j| {
                c[(i, j)] * rho * g * l.powi(hydrostatic_exponent(Dof::ALL[i], Dof::ALL[j]))
            }),
            None => {
                return Err(HydroError::invalid(
                    &path,
                    "no hydrostatic stiffness (a ROOT.hst file, or the C(3,3) line of a .out)",
                ))
            }
        };
        let (added_mass_inf, estimated) = match data.added_mass_inf_bar {
            Some(a) => (scale_rad(&a, 1.0), false),
            None => (Matrix3::zeros(), true),
        };
        let mut db = HydroDatabase {
            source,
            radius_m: None,
            draft_m: None,
            depth_m: data.depth_m,
            density_kg_m3: rho,
            gravity_m_s2: g,
            displaced_volume_m3: data.volume_bar.map(|v| v * l.powi(3)),
            omega_rad_s: data.omega_rad_s,
            added_mass,
            damping,
            excitation,
            added_mass_inf,
            added_mass_inf_estimated: estimated,
            hydrostatic_stiffness,
        };
        if estimated {
            for d in Dof::ALL {
                let a_inf = memory::estimate_added_mass_inf(&db, d);
                db.added_mass_inf[(d as usize, d as usize)] = a_inf;
            }
        }
        db.check_finite(&path)?;
        Ok(db)
    }

    fn check_finite(&self, path: &Path) -> Result<()> {
        let bad = self
            .added_mass
            .iter()
            .any(|m| m.iter().any(|v| !v.is_finite()))
            || self
                .damping
                .iter()
                .any(|m| m.iter().any(|v| !v.is_finite()))
            || self
                .excitation
                .iter()
                .any(|x| x.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())));
        if bad {
            return Err(HydroError::invalid(path, "non-finite coefficient"));
        }
        Ok(())
    }

    /// Lowest frequency of the table.
    pub fn omega_min(&self) -> f64 {
        self.omega_rad_s.first().copied().unwrap_or(0.0)
    }

    /// Highest frequency of the table.
    pub fn omega_max(&self) -> f64 {
        self.omega_rad_s.last().copied().unwrap_or(0.0)
    }

    /// Index and weight for linear interpolation at ω, or an error outside the table.
    fn bracket(&self, omega_rad_s: f64) -> Result<(usize, f64)> {
        let w = &self.omega_rad_s;
        let (lo, hi) = (self.omega_min(), self.omega_max());
        if !(omega_rad_s >= lo * (1.0 - 1e-9) && omega_rad_s <= hi * (1.0 + 1e-9)) {
            return Err(HydroError::Parameter(format!(
                "ω = {omega_rad_s} rad/s is outside the database {} ({lo:.4} to {hi:.4} rad/s)",
                self.source
            )));
        }
        let k = w
            .partition_point(|&x| x <= omega_rad_s)
            .clamp(1, w.len() - 1);
        let t = ((omega_rad_s - w[k - 1]) / (w[k] - w[k - 1])).clamp(0.0, 1.0);
        Ok((k - 1, t))
    }

    /// Diagonal coefficients of one mode at ω, interpolated linearly (the excitation in
    /// real and imaginary parts).
    pub fn mode_at(&self, dof: Dof, omega_rad_s: f64) -> Result<ModeCoefficients> {
        let (k, t) = self.bracket(omega_rad_s)?;
        let i = dof as usize;
        let lerp = |a: f64, b: f64| a + (b - a) * t;
        let x0 = self.excitation[k][i];
        let x1 = self.excitation[k + 1][i];
        Ok(ModeCoefficients {
            added_mass: lerp(self.added_mass[k][(i, i)], self.added_mass[k + 1][(i, i)]),
            damping: lerp(self.damping[k][(i, i)], self.damping[k + 1][(i, i)]),
            excitation: Complex::new(lerp(x0.re, x1.re), lerp(x0.im, x1.im)),
        })
    }

    /// The damping of one mode over the whole table.
    pub fn damping_of(&self, dof: Dof) -> Vec<f64> {
        let i = dof as usize;
        self.damping.iter().map(|m| m[(i, i)]).collect()
    }

    /// The added mass of one mode over the whole table.
    pub fn added_mass_of(&self, dof: Dof) -> Vec<f64> {
        let i = dof as usize;
        self.added_mass.iter().map(|m| m[(i, i)]).collect()
    }

    /// Linear blend `(1 − t)·self + t·other` at `self`'s frequencies (`other` is
    /// interpolated onto them). Both must share depth and radius.
    pub fn blend(&self, other: &HydroDatabase, t: f64, source: String) -> Result<HydroDatabase> {
        let mut out = self.clone();
        out.source = source;
        let mix = |a: f64, b: f64| a + (b - a) * t;
        let mut omega = Vec::new();
        let (mut am, mut bm, mut xm) = (Vec::new(), Vec::new(), Vec::new());
        for (k, &w) in self.omega_rad_s.iter().enumerate() {
            let Ok((j, s)) = other.bracket(w) else {
                continue;
            };
            let om = |m: &[Matrix3<f64>]| m[j] + (m[j + 1] - m[j]) * s;
            let oa = om(&other.added_mass);
            let ob = om(&other.damping);
            let ox = other.excitation[j]
                + (other.excitation[j + 1] - other.excitation[j]) * Complex::new(s, 0.0);
            omega.push(w);
            am.push(self.added_mass[k].zip_map(&oa, mix));
            bm.push(self.damping[k].zip_map(&ob, mix));
            xm.push(self.excitation[k].zip_map(&ox, |a, b| a + (b - a) * Complex::new(t, 0.0)));
        }
        if omega.len() < 2 {
            return Err(HydroError::Resolve(format!(
                "{} and {} share no frequency band to interpolate over",
                self.source, other.source
            )));
        }
        out.omega_rad_s = omega;
        out.added_mass = am;
        out.damping = bm;
        out.excitation = xm;
        out.added_mass_inf = self.added_mass_inf.zip_map(&other.added_mass_inf, mix);
        out.hydrostatic_stiffness = self
            .hydrostatic_stiffness
            .zip_map(&other.hydrostatic_stiffness, mix);
        out.draft_m = match (self.draft_m, other.draft_m) {
            (Some(a), Some(b)) => Some(mix(a, b)),
            _ => None,
        };
        out.displaced_volume_m3 = match (self.displaced_volume_m3, other.displaced_volume_m3) {
            (Some(a), Some(b)) => Some(mix(a, b)),
            _ => None,
        };
        Ok(out)
    }
}

impl RadiationTable for HydroDatabase {
    fn mode_table(&self, dof: Dof) -> ModeTable<'_> {
        let i = dof as usize;
        ModeTable {
            omega_rad_s: &self.omega_rad_s,
            damping: self.damping_of(dof),
            added_mass: self.added_mass_of(dof),
            added_mass_inf: self.added_mass_inf[(i, i)],
        }
    }
}
