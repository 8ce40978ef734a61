//! A scenario prepared for a model: the hydrodynamic database resolved by draft, the wave
//! field, the force element and the PTO laws. Both models are built from a [`Setup`].

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::Serialize;

use crate::hydro::fitted::{fit_mode_stored, FitOrigin, FitStore, FittedMode, NoFitStore};
use crate::hydro::force::{
    BuoyHydro, DragLaw, FroudeKrylovChoice, HydroConfig, HydrostaticChoice, RadiationChoice,
};
use crate::hydro::mesh::HullMesh;
use crate::hydro::{self, memory, BuoyQuery, Dof, HydroDatabase, HydroError};
use crate::mechanism::{Mechanism, MechanismError};
use crate::pto::{BrakeLaw, Brmc, Guide, HfwBranch, MechanismLosses, PtoModel, ShaftFriction};
use crate::scenario::{self, Scenario, ScenarioError};
use crate::waves::{self, WaveError, WaveField};

/// Why a scenario could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The scenario is wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The hydrodynamic database is wrong or does not fit the scenario.
    #[error(transparent)]
    Hydro(#[from] HydroError),
    /// The wave is wrong.
    #[error(transparent)]
    Wave(#[from] WaveError),
}

/// Result of this module.
pub type Result<T> = std::result::Result<T, SetupError>;

/// What radiation model a run used.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RadiationInfo {
    /// `memory`, `constant` or `none`.
    pub kind: String,
    /// Heave state-space order (memory).
    pub heave_order: usize,
    /// Surge state-space order (memory).
    pub surge_order: usize,
    /// Worst fit error of the heave model.
    pub heave_fit_error: f64,
    /// Worst fit error of the surge model.
    pub surge_fit_error: f64,
    /// Frequency of constant coefficients.
    pub constant_omega_rad_s: Option<f64>,
}

/// The default database folder, used when a scenario names none.
pub fn default_database() -> PathBuf {
    PathBuf::from(crate::builtin::HYDRO_DATABASE)
}

/// The wave field a scenario describes.
pub fn wave_field(scn: &Scenario) -> Result<WaveField> {
    let depth = scn.water.depth_m.metres();
    let g = scn.water.gravity_m_s2;
    let ramp = scn.simulation.ramp_s;
    Ok(match &scn.wave {
        scenario::Wave::Still => WaveField::still(depth, g),
        scenario::Wave::Regular {
            height_m,
            frequency_rad_s,
        } => WaveField::regular(*height_m, *frequency_rad_s, depth, g, ramp)?,
        scenario::Wave::Irregular {
            spectrum,
            omega_min_rad_s,
            omega_max_rad_s,
            components,
            seed,
        } => {
            let spec = *spectrum;
            let band = waves::Band {
                omega_min_rad_s: *omega_min_rad_s,
                omega_max_rad_s: *omega_max_rad_s,
                components: *components,
            };
            WaveField::from_spectrum(&spec, band, depth, g, ramp, *seed)?
        }
        scenario::Wave::Measured { elevation_csv } => {
            let (t, eta) = read_elevation_csv(elevation_csv)?;
            WaveField::from_measured(&t, &eta, depth, g, ramp)?
        }
    })
}

/// Reads a measured elevation record: a header line, then `time_s,elevation_m` rows.
fn read_elevation_csv(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        SetupError::Scenario(ScenarioError::Invalid {
            origin: path.display().to_string(),
            line: None,
            key: "wave.elevation_csv".into(),
            set: None,
            message: format!("cannot read the elevation record: {e}"),
        })
    })?;
    let mut t = Vec::new();
    let mut eta = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || (n == 0 && line.contains("time")) {
            continue;
        }
        let mut it = line.split(',').map(str::trim);
        let parse = |s: Option<&str>| {
            s.and_then(|x| x.parse::<f64>().ok())
                .filter(|x| x.is_finite())
        };
        match (parse(it.next()), parse(it.next())) {
            (Some(a), Some(b)) => {
                t.push(a);
                eta.push(b);
            }
            _ => {
                return Err(SetupError::Scenario(ScenarioError::Invalid {
                    origin: path.display().to_string(),
                    line: Some(n + 1),
                    key: "wave.elevation_csv".into(),
                    set: None,
                    message: format!("expected `time_s,elevation_m` numbers, found {line:?}"),
                }))
            }
        }
    }
    Ok((t, eta))
}

/// The frequency constant radiation coefficients are taken at: the regular wave's, the
/// spectrum's peak, or (still water) the buoy's undamped natural frequency in heave.
fn constant_frequency(scn: &Scenario, db: &HydroDatabase, field: &WaveField) -> Result<f64> {
    match &scn.wave {
        scenario::Wave::Regular {
            frequency_rad_s, ..
        } => Ok(*frequency_rad_s),
        scenario::Wave::Still => {
            let s = db.hydrostatic_stiffness[(1, 1)];
            let mut w = (s / scn.buoy.mass_kg)
                .sqrt()
                .clamp(db.omega_min(), db.omega_max());
            for _ in 0..50 {
                let a = db.mode_at(Dof::Heave, w)?.added_mass;
                w = (s / (scn.buoy.mass_kg + a))
                    .sqrt()
                    .clamp(db.omega_min(), db.omega_max());
            }
            Ok(w)
        }
        _ => {
            let peak = field
                .components
                .iter()
                .max_by(|a, b| a.amplitude_m.total_cmp(&b.amplitude_m))
                .map(|c| c.omega_rad_s)
                .unwrap_or(1.0);
            Ok(peak)
        }
    }
}

/// The PTO a scenario describes.
pub fn pto_model(scn: &Scenario) -> PtoModel {
    let p = &scn.pto;
    if !p.enabled {
        return PtoModel::None;
    }
    if let Some(c) = p.linear_damping_n_s_m {
        return PtoModel::LinearDamper { damping_n_s_m: c };
    }
    PtoModel::Brmc(Brmc {
        pinion_radius_m: p.pinion_radius_m,
        gear_ratio: p.gear_ratio,
        flywheel_inertia_kg_m2: p.flywheel_inertia_kg_m2,
        brake: BrakeLaw {
            breakaway_torque_n_m: p.brake.breakaway_torque_n_m,
            coulomb_torque_n_m: p.brake.coulomb_torque_n_m,
            velocity_coefficient_s_rad: p.brake.velocity_coefficient_s_rad,
            load_coefficient_n_m_s_rad: p.load_coefficient,
        },
        friction: ShaftFriction {
            breakaway_force_n: p.friction.breakaway_force_n,
            coulomb_force_n: p.friction.coulomb_force_n,
            velocity_coefficient_s_m: p.friction.velocity_coefficient_s_m,
            viscous_coefficient_n_s_m: p.friction.viscous_coefficient_n_s_m,
        },
        losses: mechanism_losses(&p.losses),
    })
}

/// The HFW's branch on the rack of a scenario that has one (`control.inertia` enabled
/// with `branch = "rack"` on a BRMC), with the chamber empty: its pinion and gear stage
/// of `control.inertia`, the meshes' efficiencies of `[pto.losses]`.
pub fn hfw_branch(scn: &Scenario) -> Option<HfwBranch> {
    let (pinion_radius_m, gear_ratio) = scn.control.inertia.rack_branch()?;
    if !matches!(pto_model(scn), PtoModel::Brmc(_)) {
        return None;
    }
    let l = &scn.pto.losses;
    Some(HfwBranch {
        pinion_radius_m,
        gear_ratio,
        inertia_kg_m2: scn.control.inertia.chamber.inertia_empty_kg_m2,
        efficiency: l.rack_mesh_efficiency * l.gear_mesh_efficiency,
    })
}

/// The shaft guide of a scenario with a BRMC: its bushings from the mechanism
/// description (`frame.urdf`, or `urdf/wec.urdf`) and `pto.losses.guide_friction_coefficient`.
/// `None` without a BRMC, or when the URDF gives no bushings and μ_g = 0 (then nothing
/// depends on them); with μ_g > 0 a URDF without them is an error naming the file.
pub fn guide(scn: &Scenario) -> std::result::Result<Option<Guide>, MechanismError> {
    if !matches!(pto_model(scn), PtoModel::Brmc(_)) {
        return Ok(None);
    }
    let mu = scn.pto.losses.guide_friction_coefficient;
    let path = scn
        .frame
        .urdf
        .clone()
        .unwrap_or_else(crate::mechanism::default_urdf);
    let text = crate::builtin::read_to_string(&path).map_err(|e| MechanismError::Read {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let geometry = match known_guide(&path, &text) {
        Some(g) => Ok(g),
        None => Mechanism::from_str(&text, &path).and_then(|m| m.guide_geometry()),
    };
    match geometry {
        Ok(geometry) => {
            remember_guide(&path, &text, geometry);
            Ok(Some(Guide {
                geometry,
                friction_coefficient: mu,
            }))
        }
        Err(_) if mu == 0.0 => Ok(None),
        Err(e) => Err(e),
    }
}

/// The guide geometries of the mechanism files read so far in this process, by path and
/// text (a sweep's runs share one file: parsing the URDF again for each cost about as
/// much as a 60 s run). An edited file has another text, so it is read afresh.
static GUIDES: std::sync::Mutex<Vec<(PathBuf, String, crate::mechanism::GuideGeometry)>> =
    std::sync::Mutex::new(Vec::new());

/// The most mechanism files kept in [`GUIDES`].
const GUIDES_KEPT: usize = 8;

fn known_guide(path: &Path, text: &str) -> Option<crate::mechanism::GuideGeometry> {
    let guides = GUIDES.lock().ok()?;
    guides
        .iter()
        .find(|(p, t, _)| p == path && t == text)
        .map(|(.., g)| *g)
}

fn remember_guide(path: &Path, text: &str, geometry: crate::mechanism::GuideGeometry) {
    if let Ok(mut guides) = GUIDES.lock() {
        if guides.iter().any(|(p, t, _)| p == path && t == text) {
            return;
        }
        if guides.len() >= GUIDES_KEPT {
            guides.remove(0);
        }
        guides.push((path.to_path_buf(), text.to_string(), geometry));
    }
}

/// The losses of a `[pto.losses]` table.
pub fn mechanism_losses(l: &scenario::Losses) -> MechanismLosses {
    MechanismLosses {
        rack_mesh_efficiency: l.rack_mesh_efficiency,
        gear_mesh_efficiency: l.gear_mesh_efficiency,
        clutch_drag_torque_n_m: l.clutch_drag_torque_n_m,
        bearing_drag_torque_n_m: l.bearing_drag_torque_n_m,
        bearing_viscous_n_m_s_rad: l.bearing_viscous_n_m_s_rad,
        guide_friction_coefficient: l.guide_friction_coefficient,
        separating_ratio: if l.guide_friction_coefficient > 0.0 {
            l.pressure_angle_deg.to_radians().tan()
        } else {
            0.0
        },
    }
}

/// Everything a model needs, built from a scenario.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// The database (resolved by draft).
    pub database: HydroDatabase,
    /// The wave.
    pub wave: WaveField,
    /// The force element.
    pub hydro: BuoyHydro,
    /// Radiation description.
    pub radiation: RadiationInfo,
}

/// What the dear part of preparing a scenario depends on: the database it resolves
/// (folder or file, the buoy's radius and draft, the water's depth and density) and the
/// radiation fit's tolerance (memory radiation only). Scenarios with the same key share
/// one [`Preparation`] whatever their waves, loads, masses of the same draft or models.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PreparationKey {
    database: PathBuf,
    /// Radius, draft, depth and density, as bits.
    geometry_bits: [u64; 4],
    /// The memory fit's tolerance as bits; `None` without memory radiation.
    memory_tolerance_bits: Option<u64>,
}

impl PreparationKey {
    /// The key of a scenario.
    pub fn of(scn: &Scenario) -> Result<Self> {
        let (database, query) = database_query(scn)?;
        Ok(Self {
            database,
            geometry_bits: [
                query.radius_m.to_bits(),
                query.draft_m.to_bits(),
                query.depth_m.to_bits(),
                query.density_kg_m3.to_bits(),
            ],
            memory_tolerance_bits: memory_tolerance(scn).map(f64::to_bits),
        })
    }

    /// The database path the key resolves.
    pub fn database(&self) -> &Path {
        &self.database
    }

    /// The draft of the key's buoy, m.
    pub fn draft_m(&self) -> f64 {
        f64::from_bits(self.geometry_bits[1])
    }
}

/// The dear part of a scenario's setup, made once and shared (`Arc`) by every run of the
/// same [`PreparationKey`]: the database resolved for the buoy's draft and, with memory
/// radiation, the surge and heave state-space fits.
#[derive(Debug, Clone)]
pub struct Preparation {
    /// What it was made for.
    pub key: PreparationKey,
    /// The resolved database.
    pub database: HydroDatabase,
    /// Surge and heave radiation fits (memory radiation only).
    pub fits: Option<[FittedMode; 2]>,
    /// How many of the fits came from the fit store (0 to 2).
    pub fits_stored: usize,
}

/// The database folder or file of a scenario and what it asks of it.
pub fn database_query(scn: &Scenario) -> Result<(PathBuf, BuoyQuery)> {
    let draft_m = scn.draft_m()?;
    let db_path = scn
        .buoy
        .hydro_database
        .clone()
        .unwrap_or_else(default_database);
    let query = BuoyQuery {
        radius_m: scn.buoy.radius_m,
        draft_m,
        depth_m: scn.water.depth_m.metres(),
        density_kg_m3: scn.water.density_kg_m3,
    };
    Ok((db_path, query))
}

/// The memory fit's tolerance of a scenario (`None` without memory radiation).
fn memory_tolerance(scn: &Scenario) -> Option<f64> {
    match scn.hydro.radiation {
        scenario::Radiation::Memory => Some(memory::DEFAULT_TOLERANCE),
        scenario::Radiation::Constant => None,
    }
}

/// Resolves a scenario's database and fits its radiation memory, taking fits from
/// `store` when it has them (and offering it those it makes).
pub fn prepare(scn: &Scenario, store: &dyn FitStore) -> Result<Preparation> {
    let key = PreparationKey::of(scn)?;
    let (db_path, query) = database_query(scn)?;
    let database = hydro::resolve(&db_path, &query)?;
    let mut fits_stored = 0;
    let fits = memory_tolerance(scn).map(|tolerance| {
        [Dof::Surge, Dof::Heave].map(|dof| {
            let (fit, origin) = fit_mode_stored(&database, dof, tolerance, store);
            fits_stored += usize::from(origin == FitOrigin::Stored);
            fit
        })
    });
    Ok(Preparation {
        key,
        database,
        fits,
        fits_stored,
    })
}

/// Preparations shared between the runs of a sweep or a search: each key is prepared
/// once (by the first run that asks; others asking meanwhile wait for it), different
/// keys in parallel. A preparation that fails is not kept (the next run asks again).
pub struct Preparations<'s> {
    store: &'s dyn FitStore,
    made: Mutex<HashMap<PreparationKey, Slot>>,
}

/// One key's preparation: empty until made; locked while it is being made.
type Slot = Arc<Mutex<Option<Arc<Preparation>>>>;

impl std::fmt::Debug for Preparations<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Preparations")
            .field("prepared", &self.prepared().len())
            .finish()
    }
}

impl<'s> Preparations<'s> {
    /// No preparation yet; fits are taken from and offered to `store`.
    pub fn new(store: &'s dyn FitStore) -> Self {
        Self {
            store,
            made: Mutex::new(HashMap::new()),
        }
    }

    /// The preparation of a scenario's key, made now if it is the first to ask.
    pub fn get(&self, scn: &Scenario) -> Result<Arc<Preparation>> {
        let key = PreparationKey::of(scn)?;
        let cell = {
            let mut made = self.made.lock().unwrap_or_else(|e| e.into_inner());
            Arc::clone(made.entry(key).or_default())
        };
        let mut slot = cell.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = slot.as_ref() {
            return Ok(Arc::clone(p));
        }
        let p = Arc::new(prepare(scn, self.store)?);
        *slot = Some(Arc::clone(&p));
        Ok(p)
    }

    /// Every preparation made so far.
    pub fn prepared(&self) -> Vec<Arc<Preparation>> {
        let made = self.made.lock().unwrap_or_else(|e| e.into_inner());
        made.values()
            .filter_map(|c| c.lock().unwrap_or_else(|e| e.into_inner()).clone())
            .collect()
    }

    /// The setup of a scenario on its shared preparation.
    pub fn setup(&self, scn: &Scenario) -> Result<Setup> {
        let prep = self.get(scn)?;
        setup_prepared(scn, &prep)
    }
}

/// Resolves the database and builds the wave and the force element of a scenario.
pub fn setup(scn: &Scenario) -> Result<Setup> {
    setup_prepared(scn, &prepare(scn, &NoFitStore)?)
}

/// Builds the wave and the force element of a scenario on a preparation made for its
/// key ([`prepare`], [`Preparations`]); the same setup as [`setup`], bit for bit.
pub fn setup_prepared(scn: &Scenario, prep: &Preparation) -> Result<Setup> {
    if PreparationKey::of(scn)? != prep.key {
        return Err(SetupError::Hydro(HydroError::Parameter(format!(
            "a preparation for {} at draft {:.4} m was given to a scenario it was not made for",
            prep.key.database().display(),
            prep.key.draft_m()
        ))));
    }
    let database = prep.database.clone();
    let wave = wave_field(scn)?;
    let radiation_choice = match scn.hydro.radiation {
        scenario::Radiation::Memory => RadiationChoice::Memory {
            tolerance: memory::DEFAULT_TOLERANCE,
        },
        scenario::Radiation::Constant => RadiationChoice::Constant {
            omega_rad_s: constant_frequency(scn, &database, &wave)?,
        },
    };
    let config = HydroConfig {
        radius_m: scn.buoy.radius_m,
        hull: scn.buoy.hull,
        mass_kg: scn.buoy.mass_kg,
        density_kg_m3: scn.water.density_kg_m3,
        gravity_m_s2: scn.water.gravity_m_s2,
        radiation: radiation_choice,
        hydrostatics: match scn.hydro.hydrostatics {
            scenario::Hydrostatics::Linear => HydrostaticChoice::Linear,
            scenario::Hydrostatics::SphereCap => HydrostaticChoice::SphereCap,
            scenario::Hydrostatics::Mesh => HydrostaticChoice::Mesh,
        },
        froude_krylov: match scn.hydro.froude_krylov {
            scenario::FroudeKrylov::Linear => FroudeKrylovChoice::Linear,
            scenario::FroudeKrylov::Mesh => FroudeKrylovChoice::Mesh,
        },
        drag_coefficient: scn.buoy.drag_coefficient,
        drag_law: DragLaw {
            relative_velocity: scn.hydro.drag_velocity == scenario::DragVelocity::Relative,
            instantaneous_area: scn.hydro.drag_area == scenario::DragArea::Instantaneous,
        },
    };
    // A named mesh is read (and its errors reported) whether or not a mesh model uses it.
    let mut hull = match &scn.buoy.mesh {
        Some(path) => Some(HullMesh::load(path)?),
        None => None,
    };
    if config.hydrostatics == HydrostaticChoice::Mesh
        || config.froude_krylov == FroudeKrylovChoice::Mesh
    {
        let used =
            hull.get_or_insert_with(|| HullMesh::default_of(scn.buoy.hull, scn.buoy.radius_m));
        check_floats_on(scn, used)?;
    }
    let mut hydro =
        BuoyHydro::with_parts(&database, &wave, config, prep.fits.as_ref(), hull.as_ref())?;
    if config.hydrostatics == HydrostaticChoice::Mesh {
        if let Some(m) = hydro.mesh.as_mut() {
            // Along the shaft at the frame's tilt, over the stroke and what the end-stops
            // let the buoy press into them.
            m.tabulate_shaft(scn.frame.tilt_deg.to_radians(), scn.buoy.stroke_m + 0.1);
        }
    }
    let radiation = match &hydro.radiation {
        hydro::force::Radiation::None => RadiationInfo {
            kind: "none".into(),
            ..Default::default()
        },
        hydro::force::Radiation::Constant { .. } => RadiationInfo {
            kind: "constant".into(),
            constant_omega_rad_s: match radiation_choice {
                RadiationChoice::Constant { omega_rad_s } => Some(omega_rad_s),
                _ => None,
            },
            ..Default::default()
        },
        hydro::force::Radiation::Memory { models, .. } => RadiationInfo {
            kind: "memory".into(),
            surge_order: models[0].order,
            heave_order: models[1].order,
            surge_fit_error: models[0].fit_error.worst(),
            heave_fit_error: models[1].fit_error.worst(),
            constant_omega_rad_s: None,
        },
    };
    Ok(Setup {
        scenario: scn.clone(),
        database,
        wave,
        hydro,
        radiation,
    })
}

/// The steady-state window's length. For a regular wave the window is shortened to a
/// whole number of wave periods (at least one), so that mean powers carry no part-cycle
/// bias; otherwise it is `simulation.window_s`. It ends with the run; the driver takes
/// its start between two steps where it falls (the ledgers interpolated), so that its
/// figures do not depend on the step.
pub fn window_length_s(scn: &Scenario) -> f64 {
    let mut window = scn.simulation.window_s;
    if let scenario::Wave::Regular {
        frequency_rad_s, ..
    } = scn.wave
    {
        let period = 2.0 * std::f64::consts::PI / frequency_rad_s;
        let n = (window / period).floor().max(1.0);
        if n * period <= scn.simulation.duration_s {
            window = n * period;
        }
    }
    window
}

/// Refuses a buoy its mesh hull cannot float (the mesh models' hull: `buoy.mesh`, or the
/// hull generated for `buoy.hull`), as bad input on `buoy.mass_kg` with the range allowed.
fn check_floats_on(scn: &Scenario, hull: &HullMesh) -> Result<()> {
    let rho = scn.water.density_kg_m3;
    let limit_kg = hull.volume_m3() * rho;
    if scn.buoy.mass_kg <= limit_kg {
        return Ok(());
    }
    Err(SetupError::Scenario(ScenarioError::Invalid {
        origin: scn
            .source
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| scenario::NO_FILE.to_string()),
        line: None,
        key: "buoy.mass_kg".to_string(),
        set: None,
        message: format!(
            "{} kg would sink the buoy: its hull {} displaces at most {:.4} m³, {limit_kg:.2} kg \
             of water at {rho} kg/m³; expected 0 < mass_kg ≤ {limit_kg:.2}",
            scn.buoy.mass_kg,
            hull.source,
            hull.volume_m3()
        ),
    }))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::run::{self, NoObserver};
    use crate::ModelKind;

    fn scenario(set: &[&str]) -> Scenario {
        let mut all = vec![
            "simulation.duration_s=4".to_string(),
            "simulation.window_s=2".to_string(),
            "simulation.ramp_s=1".to_string(),
        ];
        all.extend(set.iter().map(|s| s.to_string()));
        Scenario::load(Path::new("builtin:scenarios/thesis/ch3-case2.toml"), &all).unwrap()
    }

    #[test]
    fn runs_of_one_draft_share_a_preparation_and_match_a_fresh_setup() {
        let store = NoFitStore;
        let shared = Preparations::new(&store);
        let a = scenario(&["pto.load_coefficient=0.3"]);
        let b = scenario(&["wave.period_s=3", "wave.height_m=0.1"]);
        let heavy = scenario(&["buoy.mass_kg=178"]);
        assert_eq!(
            PreparationKey::of(&a).unwrap(),
            PreparationKey::of(&b).unwrap()
        );
        assert_ne!(
            PreparationKey::of(&a).unwrap(),
            PreparationKey::of(&heavy).unwrap()
        );
        let pa = shared.get(&a).unwrap();
        assert!(Arc::ptr_eq(&pa, &shared.get(&b).unwrap()));
        assert!(!Arc::ptr_eq(&pa, &shared.get(&heavy).unwrap()));
        assert_eq!(shared.prepared().len(), 2);
        assert_eq!(pa.fits_stored, 0);
        // Constant radiation needs no fit: another key.
        let constant = scenario(&["hydro.radiation=constant"]);
        assert!(shared.get(&constant).unwrap().fits.is_none());
        assert_eq!(shared.prepared().len(), 3);
        // The outputs of a shared preparation are those of a fresh setup, bit for bit.
        for scn in [&a, &b, &heavy, &constant] {
            let mut fresh = run::run(ModelKind::Lumped, scn, &mut NoObserver).unwrap();
            let mut prepared =
                run::run_prepared(ModelKind::Lumped, scn, &shared, &mut NoObserver).unwrap();
            fresh.summary.wall_time_s = 0.0;
            prepared.summary.wall_time_s = 0.0;
            assert_eq!(fresh.summary, prepared.summary);
            assert_eq!(fresh.samples, prepared.samples);
        }
        // A preparation is refused for a scenario of another key.
        let e = setup_prepared(&heavy, &pa).unwrap_err().to_string();
        assert!(e.contains("not made for"), "{e}");
    }
}
