//! The hydrodynamic force element on the buoy, in its own surge/heave axes (x along the
//! waves, z up): linear wave excitation with phase, radiation (constant coefficients or
//! Cummins memory as a state space), Morison drag and hydrostatics (linear or exact
//! sphere cap). Both the lumped and the multibody model apply this same element.

use nalgebra::Complex;

use super::database::HydroDatabase;
use super::dof::Dof;
use super::error::{HydroError, Result};
use super::fitted::FittedMode;
use super::hydrostatics::{self, HullShape};
use super::memory::{self, DiscreteStateSpace, StateSpace};
use super::mesh::{HullMesh, HullPose, MeshHydro, Wrench};
use crate::waves::WaveField;

/// Index of surge in the `[f64; 2]` arrays of this module.
pub const SURGE: usize = 0;
/// Index of heave in the `[f64; 2]` arrays of this module.
pub const HEAVE: usize = 1;

/// How the radiation force is modelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RadiationChoice {
    /// No radiation at all (for reference mechanisms and tests).
    None,
    /// The study's constant coefficients A(ω), B(ω) at one frequency.
    Constant {
        /// The frequency the coefficients are taken at.
        omega_rad_s: f64,
    },
    /// Cummins' equation with a state-space memory fitted to the database.
    Memory {
        /// Relative fit tolerance.
        tolerance: f64,
    },
}

/// How the hydrostatic restoring force is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HydrostaticChoice {
    /// F = −C33·z with the database's stiffness.
    Linear,
    /// F = ρ g V_cap(d₀ − z) − M g, the exact submerged cap of the hemisphere.
    SphereCap,
    /// Still-water pressure integrated over the hull mesh's wetted panels, in all six
    /// DOF ([`super::mesh`]).
    Mesh,
}

/// How the Froude–Krylov (incident-wave pressure) part of the excitation is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FroudeKrylovChoice {
    /// Inside the BEM excitation (linear, on the mean wetted surface).
    #[default]
    Linear,
    /// The incident wave's pressure on the hull mesh under the instantaneous surface;
    /// the BEM excitation then keeps only its diffraction part (BEM − linear FK).
    Mesh,
}

/// Everything the force element needs besides the database and the wave.
#[derive(Debug, Clone, Copy)]
pub struct HydroConfig {
    /// Buoy radius.
    pub radius_m: f64,
    /// The hull's shape (the sphere-cap law's range, the drag areas' and the default
    /// mesh's).
    pub hull: HullShape,
    /// Buoy mass (everything that moves with it along the shaft).
    pub mass_kg: f64,
    /// Water density.
    pub density_kg_m3: f64,
    /// Gravity.
    pub gravity_m_s2: f64,
    /// Radiation model.
    pub radiation: RadiationChoice,
    /// Hydrostatic model.
    pub hydrostatics: HydrostaticChoice,
    /// Froude–Krylov model.
    pub froude_krylov: FroudeKrylovChoice,
    /// Morison drag coefficient C_d.
    pub drag_coefficient: f64,
    /// Which velocity and areas the drag law takes.
    pub drag_law: DragLaw,
}

/// The form of the Morison drag law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DragLaw {
    /// Velocity relative to the water particles (at x = 0, half the instantaneous draft
    /// below the still-water level) instead of the study's absolute velocity.
    pub relative_velocity: bool,
    /// Reference areas at the instantaneous draft instead of the rest draft.
    pub instantaneous_area: bool,
}

/// The radiation memory of one mode as the force element uses it: the fitted state space
/// and what a time-domain model needs to know about it, with A, B, C also kept row-major
/// in flat arrays (the layout the lumped model's RK4 stages read without strides or
/// bounds checks; the same numbers as the state space, summed in the same order as
/// [`StateSpace::derivative_slice`]).
/// The part of RK4's stability region a step may use (along each radiation pole's ray).
pub const RK4_STABILITY_MARGIN: f64 = 0.95;

#[derive(Debug, Clone)]
pub struct RadiationMemory {
    /// The continuous-time model (μ = C z + D v); the lumped model integrates its
    /// derivative, the multibody model steps its [`DiscreteStateSpace`].
    pub state_space: StateSpace,
    /// The fastest pole (rad/s).
    pub fastest_pole_rad_s: f64,
    /// The largest step RK4 is stable at with a margin, [`RK4_STABILITY_MARGIN`] of its
    /// stability region along every pole's ray ([`StateSpace::rk4_stable_dt_s`]).
    pub rk4_stable_dt_s: f64,
    /// Order.
    pub order: usize,
    /// Fit error of the model against the database.
    pub fit_error: memory::FitError,
    /// A by columns: ż = B v + Σ_j A[:, j] z_j is a sequence of axpys over contiguous
    /// columns, which the compiler vectorises across the rows, each row still summed
    /// as B_i v + Σ_j A_ij z_j in ascending j.
    a_cols: Vec<f64>,
    /// A's diagonal blocks when the model is in the real modal form of
    /// [`StateSpace::to_modal`], its pole pairs first: ((σ, ω) per pair, p per real pole).
    modal: Option<ModalPoles>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl RadiationMemory {
    fn from(ss: &StateSpace, fit_error: memory::FitError) -> Self {
        let n = ss.order();
        Self {
            state_space: ss.clone(),
            fastest_pole_rad_s: ss.fastest_pole_rad_s(),
            rk4_stable_dt_s: ss.rk4_stable_dt_s(RK4_STABILITY_MARGIN),
            order: n,
            fit_error,
            a_cols: ss.a.as_slice().to_vec(),
            modal: modal_layout(ss),
            b: ss.b.iter().copied().collect(),
            c: ss.c.iter().copied().collect(),
        }
    }

    /// μ = C z + D v, summed as D v + Σ_i C_i z_i, i ascending.
    pub fn output(&self, z: &[f64], velocity_m_s: f64) -> f64 {
        let mut acc = self.state_space.d * velocity_m_s;
        for (ci, zi) in self.c.iter().zip(z) {
            acc += ci * zi;
        }
        acc
    }

    /// [`Self::output`], with [`Self::derivative`] written into `dz`: in one pass over
    /// the states in the modal form (each sum in its own order, so the same bits).
    pub fn output_and_derivative(&self, z: &[f64], velocity_m_s: f64, dz: &mut [f64]) -> f64 {
        let n = self.order;
        let Some((pairs, reals)) = self.modal.as_ref().filter(|_| n > 0) else {
            self.derivative(z, velocity_m_s, dz);
            return self.output(z, velocity_m_s);
        };
        let mut acc = self.state_space.d * velocity_m_s;
        let dz = &mut dz[..n];
        let split = 2 * pairs.len();
        let (zp, zr) = z[..n].split_at(split);
        let (dp, dr) = dz.split_at_mut(split);
        let (bp, br) = self.b.split_at(split);
        let (cp, cr) = self.c[..n].split_at(split);
        for ((((d, z), b), &(sigma, omega)), c) in dp
            .chunks_exact_mut(2)
            .zip(zp.chunks_exact(2))
            .zip(bp.chunks_exact(2))
            .zip(pairs)
            .zip(cp.chunks_exact(2))
        {
            d[0] = b[0] * velocity_m_s + sigma * z[0] + omega * z[1];
            d[1] = b[1] * velocity_m_s - omega * z[0] + sigma * z[1];
            acc += c[0] * z[0];
            acc += c[1] * z[1];
        }
        for ((((d, z), b), p), c) in dr.iter_mut().zip(zr).zip(br).zip(reals).zip(cr) {
            *d = b * velocity_m_s + p * z;
            acc += c * z;
        }
        acc
    }

    /// ż = A z + B v, written into `dz`; row i summed as B_i v + Σ_j A_ij z_j.
    pub fn derivative(&self, z: &[f64], velocity_m_s: f64, dz: &mut [f64]) {
        let n = self.order;
        if n == 0 {
            return;
        }
        let dz = &mut dz[..n];
        if let Some((pairs, reals)) = &self.modal {
            // Modal form: per pair ż_i = B_i v + σ z_i + ω z_{i+1} and ż_{i+1} = B_{i+1} v
            // − ω z_i + σ z_{i+1}; per real pole ż_i = B_i v + p z_i.
            let split = 2 * pairs.len();
            let (zp, zr) = z[..n].split_at(split);
            let (dp, dr) = dz.split_at_mut(split);
            let (bp, br) = self.b.split_at(split);
            for (((d, z), b), &(sigma, omega)) in dp
                .chunks_exact_mut(2)
                .zip(zp.chunks_exact(2))
                .zip(bp.chunks_exact(2))
                .zip(pairs)
            {
                d[0] = b[0] * velocity_m_s + sigma * z[0] + omega * z[1];
                d[1] = b[1] * velocity_m_s - omega * z[0] + sigma * z[1];
            }
            for (((d, z), b), p) in dr.iter_mut().zip(zr).zip(br).zip(reals) {
                *d = b * velocity_m_s + p * z;
            }
            return;
        }
        for (out, bi) in dz.iter_mut().zip(&self.b) {
            *out = bi * velocity_m_s;
        }
        for (col, zj) in self.a_cols.chunks_exact(n).zip(z) {
            for (out, aij) in dz.iter_mut().zip(col) {
                *out += aij * zj;
            }
        }
    }
}

/// (σ, ω) of each pole pair and p of each real pole, in the modal form's order.
type ModalPoles = (Vec<(f64, f64)>, Vec<f64>);

/// The pairs' (σ, ω) and the real poles of a model in the modal form of
/// [`StateSpace::to_modal`] (pairs first, then real poles), else `None`.
fn modal_layout(ss: &StateSpace) -> Option<ModalPoles> {
    let blocks = ss.modal_blocks()?;
    let pairs: Vec<(f64, f64)> = blocks
        .iter()
        .take_while(|b| b.2 != 0.0)
        .map(|b| (b.1, b.2))
        .collect();
    let reals: Vec<f64> = blocks[pairs.len()..]
        .iter()
        .map(|b| (b.2 == 0.0).then_some(b.1))
        .collect::<Option<_>>()?;
    Some((pairs, reals))
}

/// The radiation model as built.
#[derive(Debug, Clone)]
pub enum Radiation {
    /// None.
    None,
    /// Constant A and B per DOF.
    Constant {
        /// A_11, A_33.
        added_mass_kg: [f64; 2],
        /// B_11, B_33.
        damping_n_s_m: [f64; 2],
    },
    /// A(∞) plus memory.
    Memory {
        /// A_td(∞) of surge and heave.
        added_mass_kg: [f64; 2],
        /// A(∞) of the database, for reference.
        added_mass_bem_kg: [f64; 2],
        /// Surge and heave memory.
        models: Box<[RadiationMemory; 2]>,
    },
}

/// One excitation component: its frequency and the complex force amplitudes
/// X(ω)·a·e^{iφ} in surge and heave, so that F(t) = Re(c·e^{iωt}).
#[derive(Debug, Clone, Copy)]
struct ExcitationComponent {
    omega_rad_s: f64,
    force_n: [Complex<f64>; 2],
    /// Its wave component's index, and X(ω)·a without the phase: F(t) =
    /// Re(X·a·e^{i(ωt + φ)}) from that component's phase at the instant.
    wave_index: usize,
    force_per_phase_n: [Complex<f64>; 2],
    /// X(ω), the force per unit amplitude (kept for a change of the wave's amplitudes).
    per_amplitude_n: [Complex<f64>; 2],
}

/// The hydrodynamic force element of the buoy.
#[derive(Debug, Clone)]
pub struct BuoyHydro {
    config: HydroConfig,
    /// Draft at rest.
    pub draft_m: f64,
    /// Radiation model.
    pub radiation: Radiation,
    excitation: Vec<ExcitationComponent>,
    wave: WaveField,
    /// The database the excitation's coefficients are interpolated from (kept for a
    /// change of the wave during a run, [`BuoyHydro::set_wave`]).
    database: std::sync::Arc<HydroDatabase>,
    /// Linear heave stiffness (database C33).
    pub heave_stiffness_n_m: f64,
    /// Drag reference areas: surge (submerged section), heave (waterplane).
    pub drag_area_m2: [f64; 2],
    /// Displaced volume at rest.
    pub volume_m3: f64,
    /// The hull mesh's pressure element (mesh hydrostatics or mesh Froude–Krylov).
    pub mesh: Option<Box<MeshHydro>>,
}

/// The excitation's components of `wave` on the buoy: X(ω)·a·e^{iφ} per component in the
/// database's band (BEM − the mesh's linear Froude–Krylov force with mesh FK).
///
/// # Errors
/// [`HydroError::Parameter`] when more than 1 % of the wave's variance lies outside the
/// database's band.
fn excitation_of(
    db: &HydroDatabase,
    wave: &WaveField,
    config: &HydroConfig,
    mesh: Option<&MeshHydro>,
) -> Result<Vec<ExcitationComponent>> {
    let mut excitation = Vec::with_capacity(wave.components.len());
    let total_var: f64 = wave.components.iter().map(|c| c.amplitude_m.powi(2)).sum();
    let mut dropped_var = 0.0;
    for (wave_index, comp) in wave.components.iter().enumerate() {
        if comp.amplitude_m == 0.0 {
            continue;
        }
        let (Ok(s), Ok(h)) = (
            db.mode_at(Dof::Surge, comp.omega_rad_s),
            db.mode_at(Dof::Heave, comp.omega_rad_s),
        ) else {
            dropped_var += comp.amplitude_m.powi(2);
            continue;
        };
        let a = Complex::from_polar(comp.amplitude_m, comp.phase_rad);
        // With the mesh's Froude–Krylov force, the BEM excitation keeps its
        // diffraction part: the databases carry no FK/diffraction split, so the linear
        // FK on the mean wetted surface (the same quadrature) is taken out of it.
        let (mut xs, mut xh) = (s.excitation, h.excitation);
        if let (FroudeKrylovChoice::Mesh, Some(m)) = (config.froude_krylov, &mesh) {
            let fk = m.linear_froude_krylov(comp.wave_number_rad_m);
            xs -= fk[0];
            xh -= fk[2];
        }
        excitation.push(ExcitationComponent {
            omega_rad_s: comp.omega_rad_s,
            force_n: [xs * a, xh * a],
            wave_index,
            force_per_phase_n: [xs * comp.amplitude_m, xh * comp.amplitude_m],
            per_amplitude_n: [xs, xh],
        });
    }
    if total_var > 0.0 && dropped_var > 0.01 * total_var {
        return Err(HydroError::Parameter(format!(
            "{:.1} % of the wave's variance lies outside the database band {:.3}–{:.3} rad/s of {}",
            100.0 * dropped_var / total_var,
            db.omega_min(),
            db.omega_max(),
            db.source
        )));
    }
    Ok(excitation)
}

/// Area of the circular segment of height `d` cut from a circle of radius `a` (the
/// submerged cap's silhouette seen along x).
pub fn segment_area_m2(radius_m: f64, draft_m: f64) -> f64 {
    let a = radius_m;
    let d = draft_m.clamp(0.0, 2.0 * a);
    let c = (a - d) / a;
    a * a * c.clamp(-1.0, 1.0).acos() - (a - d) * (2.0 * a * d - d * d).max(0.0).sqrt()
}

impl BuoyHydro {
    /// Builds the element for a buoy in a wave field (fitting the radiation memory, when
    /// the configuration asks for it, to the database; the default hemisphere hull when a
    /// mesh model is chosen).
    pub fn new(db: &HydroDatabase, wave: &WaveField, config: HydroConfig) -> Result<Self> {
        Self::with_parts(db, wave, config, None, None)
    }

    /// Builds the element with the surge and heave memory fits made beforehand (for this
    /// database and the configuration's tolerance, e.g. by a shared preparation; see
    /// [`crate::setup::prepare`]; `None` fits them now, and they are used only when the
    /// configuration asks for memory radiation) and the hull mesh of the mesh models
    /// (`None`: the default hemisphere of the buoy's radius,
    /// [`HullMesh::default_hemisphere`]).
    pub fn with_parts(
        db: &HydroDatabase,
        wave: &WaveField,
        config: HydroConfig,
        fits: Option<&[FittedMode; 2]>,
        hull: Option<&HullMesh>,
    ) -> Result<Self> {
        let mesh = if config.hydrostatics == HydrostaticChoice::Mesh
            || config.froude_krylov == FroudeKrylovChoice::Mesh
        {
            let default;
            let hull = match hull {
                Some(h) => h,
                None => {
                    default = HullMesh::default_of(config.hull, config.radius_m);
                    &default
                }
            };
            Some(Box::new(MeshHydro::new(
                hull,
                config.mass_kg,
                config.density_kg_m3,
                config.gravity_m_s2,
                wave,
            )?))
        } else {
            None
        };
        let draft_m = hydrostatics::draft_for_mass_m(
            config.hull,
            config.radius_m,
            config.mass_kg,
            config.density_kg_m3,
        )?;
        let volume_m3 = config.mass_kg / config.density_kg_m3;
        let radiation = match config.radiation {
            RadiationChoice::None => Radiation::None,
            RadiationChoice::Constant { omega_rad_s } => {
                let s = db.mode_at(Dof::Surge, omega_rad_s)?;
                let h = db.mode_at(Dof::Heave, omega_rad_s)?;
                Radiation::Constant {
                    added_mass_kg: [s.added_mass, h.added_mass],
                    damping_n_s_m: [s.damping, h.damping],
                }
            }
            RadiationChoice::Memory { tolerance } => {
                let [fs, fh] = match fits {
                    Some(f) => f.clone(),
                    None => [Dof::Surge, Dof::Heave]
                        .map(|dof| FittedMode::from(&memory::fit_mode(db, dof, tolerance))),
                };
                Radiation::Memory {
                    added_mass_kg: [fs.added_mass_inf_time_domain, fh.added_mass_inf_time_domain],
                    added_mass_bem_kg: [fs.added_mass_inf_bem, fh.added_mass_inf_bem],
                    models: Box::new([
                        RadiationMemory::from(&fs.state_space, fs.error),
                        RadiationMemory::from(&fh.state_space, fh.error),
                    ]),
                }
            }
        };
        let excitation = excitation_of(db, wave, &config, mesh.as_deref())?;
        let r_wl = hydrostatics::waterplane_radius_m(config.radius_m, draft_m);
        Ok(Self {
            config,
            draft_m,
            radiation,
            excitation,
            wave: wave.clone(),
            database: std::sync::Arc::new(db.clone()),
            heave_stiffness_n_m: db.hydrostatic_stiffness[(1, 1)],
            drag_area_m2: [
                segment_area_m2(config.radius_m, draft_m),
                std::f64::consts::PI * r_wl * r_wl,
            ],
            volume_m3,
            mesh,
        })
    }

    /// Buoyancy and weight as a wrench at `pose` (moment about the body origin; the
    /// sphere-cap and linear models act in heave only).
    pub fn hydrostatic_wrench(&self, pose: &HullPose) -> Wrench {
        match (self.config.hydrostatics, &self.mesh) {
            (HydrostaticChoice::Mesh, Some(m)) => m.hydrostatic_net(pose),
            _ => Wrench {
                force_n: nalgebra::Vector3::new(
                    0.0,
                    0.0,
                    self.buoyancy_net_n(pose.displacement_m.z),
                ),
                moment_n_m: nalgebra::Vector3::zeros(),
            },
        }
    }

    /// The mesh's Froude–Krylov wrench at time `t_s` and `pose` (zero with linear FK).
    pub fn froude_krylov_wrench(&self, t_s: f64, pose: &HullPose) -> Wrench {
        match (self.config.froude_krylov, &self.mesh) {
            (FroudeKrylovChoice::Mesh, Some(m)) => m.froude_krylov(t_s, pose),
            _ => Wrench::default(),
        }
    }

    /// Potential energy of buoyancy and weight at `pose` (0 at rest): the hydrostatic
    /// wrench is its negative gradient.
    pub fn potential_energy_at_j(&self, pose: &HullPose) -> f64 {
        match (self.config.hydrostatics, &self.mesh) {
            (HydrostaticChoice::Mesh, Some(m)) => m.potential_energy_j(pose),
            _ => self.potential_energy_j(pose.displacement_m.z),
        }
    }

    /// The surge and heave radiation state-space models (memory radiation only).
    pub fn state_spaces(&self) -> Option<(StateSpace, StateSpace)> {
        match &self.radiation {
            Radiation::Memory { models, .. } => Some((
                models[SURGE].state_space.clone(),
                models[HEAVE].state_space.clone(),
            )),
            _ => None,
        }
    }

    /// The surge and heave radiation memories discretised exactly for the step `dt_s`,
    /// at rest (memory radiation only).
    pub fn discrete_radiation(&self, dt_s: f64) -> Option<[DiscreteStateSpace; 2]> {
        match &self.radiation {
            Radiation::Memory { models, .. } => Some([
                DiscreteStateSpace::new(&models[SURGE].state_space, dt_s),
                DiscreteStateSpace::new(&models[HEAVE].state_space, dt_s),
            ]),
            _ => None,
        }
    }

    /// The configuration the element was built with.
    pub fn config(&self) -> &HydroConfig {
        &self.config
    }

    /// Sets the Morison drag coefficient C_d (dimensionless, ≥ 0), so that a calibration
    /// can reuse one element instead of rebuilding the database and radiation fit.
    pub fn set_drag_coefficient(&mut self, drag_coefficient: f64) {
        self.config.drag_coefficient = drag_coefficient;
    }

    /// Gives the wave's components new amplitudes and phases, their frequencies kept
    /// (an estimator's wave identified from a measured elevation): the excitation of
    /// each component is rescaled from its transfer function X(ω), unchanged. Components
    /// outside the database band (no excitation) take their new values in the field only.
    ///
    /// # Errors
    /// [`HydroError::Parameter`] when the lengths differ from the field's components, an
    /// amplitude is not finite and ≥ 0 or a phase not finite, or the element carries the
    /// mesh's Froude–Krylov force (its own copy of the wave, integrated on the hull).
    pub fn set_wave_amplitudes_phases(
        &mut self,
        amplitude_m: &[f64],
        phase_rad: &[f64],
    ) -> Result<()> {
        let n = self.wave.components.len();
        if amplitude_m.len() != n || phase_rad.len() != n {
            return Err(HydroError::Parameter(format!(
                "the wave has {n} components: got {} amplitudes and {} phases",
                amplitude_m.len(),
                phase_rad.len()
            )));
        }
        if self.mesh.is_some() && self.config.froude_krylov == FroudeKrylovChoice::Mesh {
            return Err(HydroError::Parameter(
                "a wave identified from measurements needs hydro.froude_krylov = \"linear\"".into(),
            ));
        }
        for (i, (&a, &p)) in amplitude_m.iter().zip(phase_rad).enumerate() {
            if !(a.is_finite() && a >= 0.0 && p.is_finite()) {
                return Err(HydroError::Parameter(format!(
                    "wave component {i}: amplitude {a} m and phase {p} rad must be finite, the amplitude ≥ 0"
                )));
            }
        }
        for c in &mut self.excitation {
            let (a, p) = (amplitude_m[c.wave_index], phase_rad[c.wave_index]);
            let x = c.per_amplitude_n;
            c.force_per_phase_n = x.map(|x| x * a);
            c.force_n = x.map(|x| x * Complex::from_polar(a, p));
        }
        for (c, (&a, &p)) in self
            .wave
            .components
            .iter_mut()
            .zip(amplitude_m.iter().zip(phase_rad))
        {
            c.amplitude_m = a;
            c.phase_rad = p;
        }
        Ok(())
    }

    /// Gives the element a new wave (a change of the wave during a run,
    /// [`crate::waves::WaveChange`]): the excitation's coefficients are interpolated from
    /// the database at the new components' frequencies, as [`BuoyHydro::with_parts`]
    /// makes them. The radiation, which does not depend on the wave (memory) or was taken
    /// at the frequency the run started with (constant), is kept.
    ///
    /// # Errors
    /// [`HydroError::Parameter`] when the element carries the mesh's Froude–Krylov force
    /// (its own copy of the wave, integrated under the surface the run started with), or
    /// more than 1 % of the new wave's variance lies outside the database's band.
    pub fn set_wave(&mut self, wave: &WaveField) -> Result<()> {
        if self.mesh.is_some() && self.config.froude_krylov == FroudeKrylovChoice::Mesh {
            return Err(HydroError::Parameter(
                "a change of the wave during a run needs hydro.froude_krylov = \"linear\": the \
                 mesh's Froude–Krylov force is integrated under the wave the run started with"
                    .into(),
            ));
        }
        self.excitation = excitation_of(&self.database, wave, &self.config, self.mesh.as_deref())?;
        self.wave = wave.clone();
        Ok(())
    }

    /// The wave field.
    pub fn wave(&self) -> &WaveField {
        &self.wave
    }

    /// The added mass carried by the body's inertia (A(∞) for memory, A(ω) for constant).
    pub fn added_mass_kg(&self) -> [f64; 2] {
        match &self.radiation {
            Radiation::None => [0.0, 0.0],
            Radiation::Constant { added_mass_kg, .. } | Radiation::Memory { added_mass_kg, .. } => {
                *added_mass_kg
            }
        }
    }

    /// Excitation force (surge, heave) at time t, with the wave's ramp.
    pub fn excitation_n(&self, t_s: f64) -> [f64; 2] {
        let ramp = self.wave.ramp(t_s);
        if ramp == 0.0 {
            return [0.0, 0.0];
        }
        let mut f = [0.0, 0.0];
        for c in &self.excitation {
            let e = Complex::from_polar(1.0, c.omega_rad_s * t_s);
            f[SURGE] += (c.force_n[SURGE] * e).re;
            f[HEAVE] += (c.force_n[HEAVE] * e).re;
        }
        [f[SURGE] * ramp, f[HEAVE] * ramp]
    }

    /// Morison drag as [`Self::drag_n`], the water's velocity at the mid-draft depth z
    /// given by `water(z)` (called only by the relative-velocity law).
    pub fn drag_with_water_n(
        &self,
        heave_m: f64,
        velocity_m_s: [f64; 2],
        water: impl FnOnce(f64) -> (f64, f64),
    ) -> [f64; 2] {
        let draft_m = self.drag_draft_m(heave_m);
        let water = self.drag_water_depth_m_at(draft_m).map(water);
        self.drag_at_draft_n(draft_m, velocity_m_s, true, water)
    }

    /// The instantaneous draft d₀ − z the drag's areas and water depth are taken at, for
    /// heave displacement `heave_m` (within the hull's range).
    pub fn drag_draft_m(&self, heave_m: f64) -> f64 {
        (self.draft_m - heave_m).clamp(0.0, self.max_draft_m())
    }

    /// The depth the relative-velocity drag takes the water's velocity at, the mid-draft
    /// of the instantaneous draft `draft_m` ([`Self::drag_draft_m`]); `None` when the
    /// drag takes none (no drag, or the buoy's own velocity).
    pub fn drag_water_depth_m_at(&self, draft_m: f64) -> Option<f64> {
        let k = 0.5 * self.config.density_kg_m3 * self.config.drag_coefficient;
        (k != 0.0 && self.config.drag_law.relative_velocity).then_some(-0.5 * draft_m)
    }

    /// [`Self::drag_with_water_n`] at the instantaneous draft `draft_m`
    /// ([`Self::drag_draft_m`]) with the water's velocity there (`water`, from
    /// [`Self::drag_water_depth_m_at`]'s depth; `None` where the law takes none), the
    /// surge drag left out (0) unless `surge`: for a caller that does not take it (its
    /// area, the submerged segment, costs an arc cosine). The same bits.
    pub fn drag_at_draft_n(
        &self,
        draft_m: f64,
        velocity_m_s: [f64; 2],
        surge: bool,
        water: Option<(f64, f64)>,
    ) -> [f64; 2] {
        let k = 0.5 * self.config.density_kg_m3 * self.config.drag_coefficient;
        if k == 0.0 {
            return [0.0, 0.0];
        }
        let area = self.drag_areas_at_draft_m2(draft_m, surge);
        let w = if self.config.drag_law.relative_velocity {
            let (u, wz) = water.unwrap_or((0.0, 0.0));
            [velocity_m_s[SURGE] - u, velocity_m_s[HEAVE] - wz]
        } else {
            velocity_m_s
        };
        [
            if surge {
                -k * area[SURGE] * w[SURGE] * w[SURGE].abs()
            } else {
                0.0
            },
            -k * area[HEAVE] * w[HEAVE] * w[HEAVE].abs(),
        ]
    }

    /// The excitation's coefficients X·a per wave component (by the component's index;
    /// F(t) = Re(X·a·e^{iθ}) with its phase θ at the instant).
    pub fn excitation_per_component(
        &self,
    ) -> impl Iterator<Item = (usize, [Complex<f64>; 2])> + '_ {
        self.excitation
            .iter()
            .map(|c| (c.wave_index, c.force_per_phase_n))
    }

    /// The depths the relative-velocity drag takes the water's velocity at: the rest
    /// mid-draft and the deepest mid-draft; `None` when the drag does not (no drag, or
    /// the buoy's own velocity).
    pub fn drag_water_depth_m(&self) -> Option<(f64, f64)> {
        let k = 0.5 * self.config.density_kg_m3 * self.config.drag_coefficient;
        (k != 0.0 && self.config.drag_law.relative_velocity)
            .then(|| (-0.5 * self.draft_m, -0.5 * self.max_draft_m()))
    }

    /// Number of radiation states (surge first, then heave).
    pub fn radiation_state_len(&self) -> usize {
        self.radiation_state_len_of(true)
    }

    /// Number of radiation states with or without the surge memory's (see
    /// [`Self::radiation_of_n`]).
    pub fn radiation_state_len_of(&self, surge_memory: bool) -> usize {
        match &self.radiation {
            Radiation::Memory { models, .. } => {
                if surge_memory {
                    models[0].order + models[1].order
                } else {
                    models[1].order
                }
            }
            _ => 0,
        }
    }

    /// Radiation force (surge, heave) on the body, without the added-mass term:
    /// −μ (memory) or −B·v (constant).
    pub fn radiation_n(&self, states: &[f64], velocity_m_s: [f64; 2]) -> [f64; 2] {
        self.radiation_of_n(states, velocity_m_s, true)
    }

    /// [`Self::radiation_n`], with or without the surge memory's states. A body that never
    /// moves in surge (a vertical shaft) leaves that memory at rest and unforced: its
    /// states stay zero and its force is −D·0, so a model can leave them out of its state
    /// (`states` then holds the heave memory's only) and get the same numbers.
    pub fn radiation_of_n(
        &self,
        states: &[f64],
        velocity_m_s: [f64; 2],
        surge_memory: bool,
    ) -> [f64; 2] {
        match &self.radiation {
            Radiation::None => [0.0, 0.0],
            Radiation::Constant { damping_n_s_m, .. } => [
                -damping_n_s_m[SURGE] * velocity_m_s[SURGE],
                -damping_n_s_m[HEAVE] * velocity_m_s[HEAVE],
            ],
            Radiation::Memory { models, .. } => {
                if !surge_memory {
                    return [
                        -(models[0].state_space.d * velocity_m_s[SURGE]),
                        -models[1].output(states, velocity_m_s[HEAVE]),
                    ];
                }
                let n0 = models[0].order;
                [
                    -models[0].output(&states[..n0], velocity_m_s[SURGE]),
                    -models[1].output(&states[n0..], velocity_m_s[HEAVE]),
                ]
            }
        }
    }

    /// [`Self::radiation_of_n`] and, into `out`, [`Self::radiation_derivative_of`]: each
    /// memory's force and rates in one pass over its states (the same bits).
    pub fn radiation_with_derivative_of_n(
        &self,
        states: &[f64],
        velocity_m_s: [f64; 2],
        out: &mut [f64],
        surge_memory: bool,
    ) -> [f64; 2] {
        match &self.radiation {
            Radiation::Memory { models, .. } => {
                if !surge_memory {
                    return [
                        -(models[0].state_space.d * velocity_m_s[SURGE]),
                        -models[1].output_and_derivative(states, velocity_m_s[HEAVE], out),
                    ];
                }
                let n0 = models[0].order;
                let (o0, o1) = out.split_at_mut(n0);
                [
                    -models[0].output_and_derivative(&states[..n0], velocity_m_s[SURGE], o0),
                    -models[1].output_and_derivative(&states[n0..], velocity_m_s[HEAVE], o1),
                ]
            }
            _ => self.radiation_of_n(states, velocity_m_s, surge_memory),
        }
    }

    /// d/dt of the radiation states.
    pub fn radiation_derivative(&self, states: &[f64], velocity_m_s: [f64; 2], out: &mut [f64]) {
        self.radiation_derivative_of(states, velocity_m_s, out, true);
    }

    /// [`Self::radiation_derivative`] with or without the surge memory's states (see
    /// [`Self::radiation_of_n`]).
    pub fn radiation_derivative_of(
        &self,
        states: &[f64],
        velocity_m_s: [f64; 2],
        out: &mut [f64],
        surge_memory: bool,
    ) {
        if let Radiation::Memory { models, .. } = &self.radiation {
            if !surge_memory {
                models[1].derivative(states, velocity_m_s[HEAVE], out);
                return;
            }
            let n0 = models[0].order;
            let (o0, o1) = out.split_at_mut(n0);
            models[0].derivative(&states[..n0], velocity_m_s[SURGE], o0);
            models[1].derivative(&states[n0..], velocity_m_s[HEAVE], o1);
        }
    }

    /// The largest step RK4 is stable at on the radiation memory (infinite without it):
    /// [`RadiationMemory::rk4_stable_dt_s`] of both models.
    pub fn rk4_stable_dt_s(&self) -> f64 {
        self.rk4_stable_dt_of_s(true)
    }

    /// [`Self::rk4_stable_dt_s`] over the memories a state carries: the heave memory's
    /// alone without the surge memory (`surge_memory` false, a vertical shaft, whose
    /// surge memory stays at rest outside the state).
    pub fn rk4_stable_dt_of_s(&self, surge_memory: bool) -> f64 {
        match &self.radiation {
            Radiation::Memory { models, .. } if surge_memory => {
                models[0].rk4_stable_dt_s.min(models[1].rk4_stable_dt_s)
            }
            Radiation::Memory { models, .. } => models[1].rk4_stable_dt_s,
            _ => f64::INFINITY,
        }
    }

    /// [`Self::fastest_pole_rad_s`] over the memories a state carries.
    pub fn fastest_pole_of_rad_s(&self, surge_memory: bool) -> f64 {
        match &self.radiation {
            Radiation::Memory { models, .. } if surge_memory => models[0]
                .fastest_pole_rad_s
                .max(models[1].fastest_pole_rad_s),
            Radiation::Memory { models, .. } => models[1].fastest_pole_rad_s,
            _ => 0.0,
        }
    }

    /// The fastest radiation pole (rad/s; 0 without memory).
    pub fn fastest_pole_rad_s(&self) -> f64 {
        self.fastest_pole_of_rad_s(true)
    }

    /// Drag reference areas (surge, heave) at heave displacement `heave_m`: the
    /// submerged circular segment and the waterplane disk at the draft d₀ − z (the rest
    /// areas [`Self::drag_area_m2`] unless the law takes the instantaneous draft).
    pub fn drag_areas_m2(&self, heave_m: f64) -> [f64; 2] {
        self.drag_areas_at_draft_m2(self.drag_draft_m(heave_m), true)
    }

    /// [`Self::drag_areas_m2`] at the instantaneous draft `draft_m`, the surge area left
    /// out (0) unless `surge`.
    fn drag_areas_at_draft_m2(&self, draft_m: f64, surge: bool) -> [f64; 2] {
        if !self.config.drag_law.instantaneous_area {
            return self.drag_area_m2;
        }
        let (a, d) = (self.config.radius_m, draft_m);
        let r_wl = hydrostatics::waterplane_radius_m(a, d);
        let segment = if surge { segment_area_m2(a, d) } else { 0.0 };
        [segment, std::f64::consts::PI * r_wl * r_wl]
    }

    /// Morison drag (surge, heave) at time `t_s` on the body at heave `heave_m` moving at
    /// `velocity_m_s`: −½ ρ C_d A(d) w|w| per mode, w the body's velocity (the study's
    /// form, 3.10–3.11) or its velocity relative to the water particles, per
    /// [`DragLaw`].
    pub fn drag_n(&self, t_s: f64, heave_m: f64, velocity_m_s: [f64; 2]) -> [f64; 2] {
        self.drag_with_water_n(heave_m, velocity_m_s, |z_mid| {
            self.wave.particle_velocity_m_s(0.0, z_mid, t_s)
        })
    }

    /// The deepest draft the hull displaces more water at, m ([`HullShape::max_draft_m`]).
    fn max_draft_m(&self) -> f64 {
        self.config.hull.max_draft_m(self.config.radius_m)
    }

    /// Net vertical force of buoyancy and weight at heave displacement `z` from rest.
    pub fn buoyancy_net_n(&self, heave_m: f64) -> f64 {
        match self.config.hydrostatics {
            HydrostaticChoice::Linear => -self.heave_stiffness_n_m * heave_m,
            HydrostaticChoice::SphereCap => {
                let rho_g = self.config.density_kg_m3 * self.config.gravity_m_s2;
                let d = (self.draft_m - heave_m).clamp(0.0, self.max_draft_m());
                rho_g * (hydrostatics::cap_volume_m3(self.config.radius_m, d) - self.volume_m3)
            }
            HydrostaticChoice::Mesh => match &self.mesh {
                Some(m) => {
                    m.hydrostatic_net(&HullPose::translated(nalgebra::Vector3::new(
                        0.0, 0.0, heave_m,
                    )))
                    .force_n
                    .z
                }
                None => -self.heave_stiffness_n_m * heave_m,
            },
        }
    }

    /// Potential energy of buoyancy and weight at heave `z` (0 at rest), so that
    /// −dU/dz = [`Self::buoyancy_net_n`].
    pub fn potential_energy_j(&self, heave_m: f64) -> f64 {
        match self.config.hydrostatics {
            HydrostaticChoice::Linear => 0.5 * self.heave_stiffness_n_m * heave_m * heave_m,
            HydrostaticChoice::SphereCap => {
                let a = self.config.radius_m;
                let d_max = self.max_draft_m();
                let rho_g = self.config.density_kg_m3 * self.config.gravity_m_s2;
                // W(d) = ∫₀^d V(s) ds = π(a d³/3 − d⁴/12) on [0, d_max] (a for the
                // hemisphere, 2a for the sphere); linear in d outside.
                let w = |d: f64| {
                    let dc = d.clamp(0.0, d_max);
                    let inside = std::f64::consts::PI * (a * dc.powi(3) / 3.0 - dc.powi(4) / 12.0);
                    inside + (d - dc) * hydrostatics::cap_volume_m3(a, dc)
                };
                rho_g * (w(self.draft_m - heave_m) - w(self.draft_m) + self.volume_m3 * heave_m)
            }
            HydrostaticChoice::Mesh => match &self.mesh {
                Some(m) => m.potential_energy_j(&HullPose::translated(nalgebra::Vector3::new(
                    0.0, 0.0, heave_m,
                ))),
                None => 0.5 * self.heave_stiffness_n_m * heave_m * heave_m,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn memory_of(a: &[f64]) -> RadiationMemory {
        let ss = StateSpace {
            a: DMatrix::from_row_slice(3, 3, a),
            b: DVector::from_vec(vec![0.7, -1.1, 2.0]),
            c: DVector::from_vec(vec![4.0, 0.5, -1.0]),
            d: 0.0,
        };
        let err = memory::FitError {
            damping: 0.0,
            added_mass: 0.0,
        };
        RadiationMemory::from(&ss, err)
    }

    /// The modal path of the derivative gives what the dense product A z + B v gives.
    #[test]
    fn the_modal_derivative_is_the_dense_one() {
        let modal = [-0.5, 2.0, 0.0, -2.0, -0.5, 0.0, 0.0, 0.0, -1.5];
        let dense = [0.0, 1.0, 0.0, -9.0, -1.2, 0.3, 0.0, 0.0, -1.5];
        let z = [0.3, -0.8, 1.7];
        for (a, is_modal) in [(modal, true), (dense, false)] {
            let m = memory_of(&a);
            assert_eq!(m.modal.is_some(), is_modal);
            let mut fast = [0.0; 3];
            m.derivative(&z, 0.9, &mut fast);
            let mut reference = [0.0; 3];
            m.state_space.derivative_slice(&z, 0.9, &mut reference);
            for (x, y) in fast.iter().zip(&reference) {
                assert!(
                    (x - y).abs() <= 1e-15 * y.abs().max(1.0),
                    "{fast:?} vs {reference:?}"
                );
            }
        }
    }
}
