//! Scenario files: the typed input of a simulation run.
//!
//! A scenario is a TOML file (see `assets/scenarios/thesis/` for the shipped ones) with the
//! tables `[simulation]`, `[water]`, `[wave]`, `[buoy]`, `[hydro]`, `[pto]` (with
//! `[pto.brake]`, `[pto.friction]` and `[pto.losses]`), `[frame]`, `[control]` and `[sensors]`. Key names carry their SI unit
//! (`height_m`, `mass_kg`, …) and are a public interface. Every key has the source study's
//! value as its default except `simulation.duration_s`, `simulation.dt_s`,
//! `simulation.window_s`, `wave.kind` and `buoy.mass_kg`, which are required.
//!
//! [`Scenario::load`] reads a file, applies `--set dotted.key=value` overrides, checks every
//! value and returns a [`Scenario`]. Every error names the file (or `<scenario>` for text
//! without a file), the line in the file where there is one, the dotted key, and what was
//! expected; an error caused by an override names the `--set` instead of a line.
//!
//! Relative paths (`buoy.hydro_database`, `wave.elevation_csv`) written in the file are
//! resolved against the folder of the scenario file; relative paths given with `--set` are
//! resolved against the current directory (and written absolute into [`Scenario::text`]).
//!
//! The code is split by concept. The error type (`error`) and the table types, one file per
//! table (`simulation`, `water`, `wave`, `buoy`, `hydro`, `pto`, `frame`, each with the
//! function that validates it), are re-exported here. Internal: `raw` (the file-shaped
//! serde structures), `keys` (allowed keys, unknown-key suggestions, key lines), `ctx`
//! (error context and the value checks) and `overrides` (`--set` and the canonical text).

mod buoy;
mod changes;
mod control;
mod ctx;
mod error;
mod frame;
mod hydraulic_params;
mod hydro;
mod keys;
mod overrides;
mod pto;
mod raw;
mod sensors;
mod simulation;
mod water;
mod wave;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::Serialize;

pub use buoy::{Buoy, HullShape};
pub use changes::{
    check_change, drop_replaced, is_loss_change_key, is_wave_change_key, Change, CHANGE_KEYS,
    TILT_CHANGE_RATE_RAD_S,
};
pub use control::{
    Control, HfwBranchPlace, InertiaControl, InertiaMode, StiffnessControl, StiffnessMode,
};
pub use error::ScenarioError;
pub use frame::Frame;
pub use hydraulic_params::{CsmParams, EhaParams, HfwChamberParams};
pub use hydro::{DragArea, DragVelocity, FroudeKrylov, HydroOptions, Hydrostatics, Radiation};
pub use pto::{Brake, Friction, Losses, Pto};
pub use sensors::Sensors;
pub use simulation::Simulation;
pub use water::{Depth, Water};
pub use wave::{SpectrumSpec, Wave};

use buoy::{build_buoy, check_start, floating_limit_kg, LIMIT_TOLERANCE};
use ctx::Ctx;
use error::one_line;
use frame::build_frame;
use hydro::build_hydro;
use keys::key_lines;
pub(crate) use keys::{edit_distance, line_of_offset};
pub use overrides::PATH_KEYS;
use overrides::{apply_override, canonical_text, parse_override};
use pto::build_pto;
use raw::RawScenario;
use simulation::build_simulation;
use water::build_water;
use wave::build_wave;

/// Result of the scenario functions.
pub type Result<T> = std::result::Result<T, ScenarioError>;

/// The largest time step the explicit parts of the model stay stable with, in s.
pub const MAX_DT_S: f64 = 0.05;

/// What `<origin>` is called in messages when the text did not come from a file.
pub const NO_FILE: &str = "<scenario>";

/// A validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Time grid of the run.
    pub simulation: Simulation,
    /// The water the buoy floats in.
    pub water: Water,
    /// The incident wave.
    pub wave: Wave,
    /// The buoy.
    pub buoy: Buoy,
    /// Choice of hydrodynamic sub-models.
    pub hydro: HydroOptions,
    /// The mechanical power take-off.
    pub pto: Pto,
    /// The tilting frame.
    pub frame: Frame,
    /// The controllers (none by default).
    pub control: Control,
    /// The rig's sensors (`[sensors]`): noisy readings recorded beside the true
    /// signals; none by default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensors: Option<Sensors>,
    /// Timed changes (`[[changes]]`), in the order they apply.
    pub changes: Vec<Change>,
    /// The file the scenario was read from (`None` when it came from a string).
    pub source: Option<PathBuf>,
    /// The scenario as run: the TOML after the overrides, re-serialised in a canonical
    /// order (comments dropped) under a short header naming the source and the overrides.
    /// The same input always gives the same text.
    pub text: String,
}

/// The largest regular-wave height over water depth before the wave breaks
/// (McCowan's solitary-wave limit, the usual depth-limited breaking criterion).
pub const BREAKING_DEPTH_RATIO: f64 = 0.78;

impl Scenario {
    /// Reads a file, applies `--set` overrides (`"dotted.key=value"`, the value parsed as a
    /// TOML value — a number, a bool, a quoted string — or else taken as a bare string, so
    /// `memory`, `inf`, `regular` work), and validates.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scenario> {
        let text = crate::builtin::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str(&text, Some(path), overrides)
    }

    /// Parses scenario text. `origin` is the file it came from (used in messages and to
    /// resolve relative paths); without it messages say `<scenario>` and relative paths are
    /// taken relative to the current directory.
    pub fn from_str(text: &str, origin: Option<&Path>, overrides: &[String]) -> Result<Scenario> {
        let origin_name = origin
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| NO_FILE.to_string());

        let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
            origin: origin_name.clone(),
            line: e.span().map(|s| line_of_offset(text, s.start)),
            message: one_line(e.message()),
        })?;

        let mut ctx = Ctx {
            origin: origin_name,
            lines: key_lines(text),
            overrides: Vec::new(),
        };
        for raw in overrides {
            let ov = parse_override(&ctx.origin, raw)?;
            apply_override(&ctx, &mut table, &ov)?;
            ctx.overrides.push(ov);
        }

        // `[[changes]]` are read after the scenario they change (`changes.rs`).
        let changes_item = table.remove("changes");
        let mut scn = build(&ctx, &table, origin)?;
        if let Some(item) = changes_item {
            scn.changes = changes::read(&ctx, text, &table, origin, &scn, &item)?;
            table.insert("changes".into(), item);
        }
        scn.text = canonical_text(&ctx, &table)?;
        Ok(scn)
    }

    /// Static-equilibrium draft of the buoy, m, from its mass, radius, hull and the water
    /// density (sphere-cap hydrostatics). A mass at the hull's limit floats at its deepest
    /// draft (the hemisphere's radius, the sphere's diameter).
    pub fn draft_m(&self) -> Result<f64> {
        let (r, m, rho) = (
            self.buoy.radius_m,
            self.buoy.mass_kg,
            self.water.density_kg_m3,
        );
        let hull = self.buoy.hull;
        let limit = floating_limit_kg(hull, r, rho);
        if m >= limit && m <= limit * (1.0 + LIMIT_TOLERANCE) {
            return Ok(hull.max_draft_m(r));
        }
        crate::hydro::hydrostatics::draft_for_mass_m(hull, r, m, rho).map_err(|e| {
            ScenarioError::Invalid {
                origin: self
                    .source
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| NO_FILE.to_string()),
                line: None,
                key: "buoy.mass_kg".to_string(),
                set: None,
                message: e.to_string(),
            }
        })
    }
}

/// The scenario of a parsed table (overrides applied, without `[[changes]]`), its text
/// left empty.
fn build(ctx: &Ctx, table: &toml::Table, origin: Option<&Path>) -> Result<Scenario> {
    let raw: RawScenario = serde_path_to_error::deserialize(toml::Value::Table(table.clone()))
        .map_err(|e| {
            let key = e.path().to_string();
            ctx.serde_error(&key, e.inner().message())
        })?;

    let wave_keys: BTreeSet<String> = table
        .get("wave")
        .and_then(toml::Value::as_table)
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    let base_dir = origin.map(|p| p.parent().unwrap_or_else(|| Path::new("")));

    let simulation = build_simulation(ctx, raw.simulation.unwrap_or_default())?;
    let water = build_water(ctx, raw.water.unwrap_or_default())?;
    let wave = build_wave(ctx, raw.wave.unwrap_or_default(), &wave_keys, base_dir)?;
    if let Wave::Regular { height_m, .. } = wave {
        let depth_m = water.depth_m.metres();
        if height_m > BREAKING_DEPTH_RATIO * depth_m {
            return Err(ctx.err(
                "wave.height_m",
                format!(
                    "a wave of {height_m} m in water.depth_m = {depth_m} m would be breaking \
                     (depth-limited: H ≤ {BREAKING_DEPTH_RATIO} × depth, McCowan); linear \
                     wave theory does not describe it; expected height_m ≤ {:.3} m",
                    BREAKING_DEPTH_RATIO * depth_m
                ),
            ));
        }
    }
    let buoy = build_buoy(ctx, raw.buoy.unwrap_or_default(), &water, base_dir)?;
    check_start(ctx, &buoy, simulation.dt_s)?;
    let hydro = build_hydro(ctx, raw.hydro.unwrap_or_default())?;
    let pto = build_pto(ctx, raw.pto.unwrap_or_default())?;
    let frame = build_frame(ctx, raw.frame.unwrap_or_default(), base_dir)?;
    let control = control::build_control(ctx, raw.control.unwrap_or_default())?;
    let sensors = sensors::build_sensors(ctx, raw.sensors, &simulation)?;

    Ok(Scenario {
        simulation,
        water,
        wave,
        buoy,
        hydro,
        pto,
        frame,
        control,
        sensors,
        source: origin.map(Path::to_path_buf),
        changes: Vec::new(),
        text: String::new(),
    })
}
