//! Scenario files: the typed input of a simulation run.
//!
//! A scenario is a TOML file (see `assets/scenarios/thesis/` for the shipped ones) with the
//! tables `[simulation]`, `[water]`, `[wave]`, `[buoy]`, `[hydro]`, `[pto]` (with
//! `[pto.brake]` and `[pto.friction]`) and `[frame]`. Key names carry their SI unit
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

use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::PI;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

/// Result of the scenario functions.
pub type Result<T> = std::result::Result<T, ScenarioError>;

/// The largest time step the explicit parts of the model stay stable with, in s.
pub const MAX_DT_S: f64 = 0.05;

/// What `<origin>` is called in messages when the text did not come from a file.
pub const NO_FILE: &str = "<scenario>";

// ---------------------------------------------------------------------------------------
// Public, validated types
// ---------------------------------------------------------------------------------------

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
    /// The file the scenario was read from (`None` when it came from a string).
    pub source: Option<PathBuf>,
    /// The scenario as run: the TOML after the overrides, re-serialised in a canonical
    /// order (comments dropped) under a short header naming the source and the overrides.
    /// The same input always gives the same text.
    pub text: String,
}

/// Time grid of a run (`[simulation]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Simulation {
    /// Length of the run, s (> 0, required).
    pub duration_s: f64,
    /// Integration time step, s (0 < dt ≤ [`MAX_DT_S`], ≤ duration, required).
    pub dt_s: f64,
    /// Steady-state window at the end of the run over which figures are taken, s
    /// (0 < window ≤ duration, required).
    pub window_s: f64,
    /// Length of the wave start-up ramp, s (≥ 0, default 10).
    pub ramp_s: f64,
    /// Sampling interval of the output time series, s (≥ dt, default 0.01).
    pub output_interval_s: f64,
}

/// The water (`[water]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Water {
    /// Water depth (default 1.2 m, the tank).
    pub depth_m: Depth,
    /// Water density, kg/m³ (> 0, default 1000).
    pub density_kg_m3: f64,
    /// Gravitational acceleration, m/s² (> 0, default 9.81).
    pub gravity_m_s2: f64,
}

impl Default for Water {
    fn default() -> Self {
        Self {
            depth_m: Depth::Finite(1.2),
            density_kg_m3: 1000.0,
            gravity_m_s2: 9.81,
        }
    }
}

/// Water depth: a number of metres, or deep water (written `"inf"` in a file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Depth {
    /// Finite depth, m (> 0).
    Finite(f64),
    /// Deep (infinite) water.
    Infinite,
}

impl Depth {
    /// The depth in metres; `f64::INFINITY` for deep water.
    pub fn metres(&self) -> f64 {
        match self {
            Depth::Finite(d) => *d,
            Depth::Infinite => f64::INFINITY,
        }
    }
}

impl Serialize for Depth {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Depth::Finite(d) => serializer.serialize_f64(*d),
            Depth::Infinite => serializer.serialize_str("inf"),
        }
    }
}

impl<'de> Deserialize<'de> for Depth {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        struct DepthVisitor;
        impl Visitor<'_> for DepthVisitor {
            type Value = Depth;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a depth in metres (a number > 0) or \"inf\" for deep water")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Depth, E> {
                Ok(if v == f64::INFINITY {
                    Depth::Infinite
                } else {
                    Depth::Finite(v)
                })
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Depth, E> {
                Ok(Depth::Finite(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Depth, E> {
                Ok(Depth::Finite(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Depth, E> {
                match v.trim().to_ascii_lowercase().as_str() {
                    "inf" | "+inf" | "infinite" | "infinity" | "deep" => Ok(Depth::Infinite),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        deserializer.deserialize_any(DepthVisitor)
    }
}

/// The incident wave (`[wave]`, chosen by `kind`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Wave {
    /// Still water (free decay).
    Still,
    /// A regular (monochromatic) wave.
    Regular {
        /// Wave height (crest to trough), m (> 0).
        height_m: f64,
        /// Angular frequency, rad/s (converted from `period_s` when that was given).
        frequency_rad_s: f64,
    },
    /// An irregular sea built from a spectrum.
    Irregular {
        /// The spectrum.
        spectrum: SpectrumSpec,
        /// Lower end of the frequency band, rad/s (default 1.5).
        omega_min_rad_s: f64,
        /// Upper end of the frequency band, rad/s (default 4.0).
        omega_max_rad_s: f64,
        /// Number of harmonic components (default 200).
        components: usize,
        /// Seed of the random phases (default 1).
        seed: u64,
    },
    /// A measured free-surface elevation record.
    Measured {
        /// The CSV file, resolved (absolute, or relative to the current directory).
        elevation_csv: PathBuf,
    },
}

/// A wave spectrum (`wave.spectrum` with its parameters).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SpectrumSpec {
    /// Pierson–Moskowitz from the wind speed at 19.4 m (MODEL.md §6; the study used 3 m/s,
    /// the default when the spectrum has no parameters).
    PiersonMoskowitzWind {
        /// Wind speed V₁₉.₄, m/s (> 0).
        wind_speed_m_s: f64,
    },
    /// Pierson–Moskowitz from its significant height and peak period.
    PiersonMoskowitz {
        /// Significant wave height H_s, m (> 0).
        significant_height_m: f64,
        /// Peak period T_p, s (> 0).
        peak_period_s: f64,
    },
    /// JONSWAP.
    Jonswap {
        /// Significant wave height H_s, m (> 0).
        significant_height_m: f64,
        /// Peak period T_p, s (> 0).
        peak_period_s: f64,
        /// Peak enhancement factor γ (≥ 1, default 3.3).
        gamma: f64,
    },
}

/// The buoy (`[buoy]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Buoy {
    /// Hemisphere radius, m (> 0, default 0.6).
    pub radius_m: f64,
    /// Total moving mass, kg (required; > 0 and no more than the water the hemisphere
    /// displaces).
    pub mass_kg: f64,
    /// Initial displacement along the shaft from static equilibrium, m (default 0).
    pub initial_position_m: f64,
    /// Initial velocity along the shaft, m/s (default 0).
    pub initial_velocity_m_s: f64,
    /// Morison drag coefficient C_d (a calibration parameter, ≥ 0, default 0).
    pub drag_coefficient: f64,
    /// Hydrodynamic database (a folder of databases, a WAMIT root, or a `.out` file),
    /// resolved; `None` means "the built-in default", which the caller resolves.
    pub hydro_database: Option<PathBuf>,
}

/// Choice of hydrodynamic sub-models (`[hydro]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct HydroOptions {
    /// Radiation model (default memory).
    pub radiation: Radiation,
    /// Hydrostatic model (default sphere-cap).
    pub hydrostatics: Hydrostatics,
}

/// Radiation model (`hydro.radiation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Radiation {
    /// Cummins equation: infinite-frequency added mass and memory convolution (`"memory"`).
    #[default]
    Memory,
    /// The study's constant coefficients at the wave frequency (`"constant"`).
    Constant,
}

/// Hydrostatic model (`hydro.hydrostatics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Hydrostatics {
    /// Exact buoyancy of the submerged spherical cap (`"sphere-cap"`).
    #[default]
    SphereCap,
    /// Linear stiffness at the equilibrium draft (`"linear"`).
    Linear,
}

/// The mechanical power take-off (`[pto]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pto {
    /// Whether the PTO is connected (default true).
    pub enabled: bool,
    /// Pinion pitch radius r_p, m (> 0, default 0.05).
    pub pinion_radius_m: f64,
    /// Gear ratio k_g of the BRMC (> 0, default 4).
    pub gear_ratio: f64,
    /// Flywheel inertia I_fl, kg·m² (> 0, default 0.0175).
    pub flywheel_inertia_kg_m2: f64,
    /// Resistive load coefficient R_u of the brake, N·m·s/rad (≥ 0, default 0.1).
    pub load_coefficient: f64,
    /// Gear backlash along the rack, m (≥ 0, default 0; used by the multibody model).
    pub backlash_m: f64,
    /// When given, an ideal linear damper F = −c·l̇ with this c, N·s/m (≥ 0), replaces
    /// the BRMC and its brake (for benchmarks); default none.
    pub linear_damping_n_s_m: Option<f64>,
    /// MR brake friction law (3.16).
    pub brake: Brake,
    /// Shaft friction law (3.17).
    pub friction: Friction,
}

impl Default for Pto {
    fn default() -> Self {
        Self {
            enabled: true,
            pinion_radius_m: 0.05,
            gear_ratio: 4.0,
            flywheel_inertia_kg_m2: 0.0175,
            load_coefficient: 0.1,
            backlash_m: 0.0,
            linear_damping_n_s_m: None,
            brake: Brake::default(),
            friction: Friction::default(),
        }
    }
}

/// MR brake law (3.16) (`[pto.brake]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Brake {
    /// Break-away torque T_br, N·m (≥ 0, default 0.15).
    pub breakaway_torque_n_m: f64,
    /// Coulomb torque T_c, N·m (≥ 0, default 0.11).
    pub coulomb_torque_n_m: f64,
    /// Velocity coefficient c_vt, s/rad (≥ 0, default 10).
    pub velocity_coefficient_s_rad: f64,
}

impl Default for Brake {
    fn default() -> Self {
        Self {
            breakaway_torque_n_m: 0.15,
            coulomb_torque_n_m: 0.11,
            velocity_coefficient_s_rad: 10.0,
        }
    }
}

/// Shaft friction law (3.17) (`[pto.friction]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Friction {
    /// Break-away force F_br, N (≥ 0, default 30.55).
    pub breakaway_force_n: f64,
    /// Coulomb force F_c, N (≥ 0, default 22.51).
    pub coulomb_force_n: f64,
    /// Velocity coefficient c_vf, s/m (≥ 0, default 10).
    pub velocity_coefficient_s_m: f64,
    /// Viscous coefficient f_v, N·s/m (≥ 0, default 0.01).
    pub viscous_coefficient_n_s_m: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Self {
            breakaway_force_n: 30.55,
            coulomb_force_n: 22.51,
            velocity_coefficient_s_m: 10.0,
            viscous_coefficient_n_s_m: 0.01,
        }
    }
}

/// The tilting frame (`[frame]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Frame {
    /// Tilt β of the shaft from the vertical, degrees (0 ≤ β < 90, default 0; the rig's
    /// mechanical limit is 15°). With a profile, the tilt before the ramp.
    pub tilt_deg: f64,
    /// Tilt after a linear actuator ramp (degrees); none for a constant tilt.
    pub tilt_final_deg: Option<f64>,
    /// Start of the ramp (s).
    pub tilt_ramp_start_s: f64,
    /// End of the ramp (s).
    pub tilt_ramp_end_s: f64,
    /// Mechanism description (URDF) of the multibody model; none for `urdf/wec.urdf`.
    pub urdf: Option<PathBuf>,
}

// ---------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------

/// Why a scenario could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: cannot read the scenario file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    #[error("{origin}{}: not valid TOML: {message}", line_part(*line))]
    Syntax {
        /// The file, or `<scenario>`.
        origin: String,
        /// 1-based line of the error, when the parser gives one.
        line: Option<usize>,
        /// What the parser said.
        message: String,
    },
    /// A `--set` override is malformed.
    #[error("{origin}: --set {text:?}: {message}")]
    Override {
        /// The file, or `<scenario>`.
        origin: String,
        /// The override as given.
        text: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A key is unknown, has the wrong type, is missing, or has a value out of range.
    #[error("{}{key}: {message}", invalid_prefix(origin, *line, set.as_deref()))]
    Invalid {
        /// The file, or `<scenario>`.
        origin: String,
        /// 1-based line of the key in the file (none when the key came from `--set` or
        /// is absent from the file).
        line: Option<usize>,
        /// The dotted key, e.g. `wave.height_m`.
        key: String,
        /// The `--set` override the value came from, if any.
        set: Option<String>,
        /// What is wrong and what was expected.
        message: String,
    },
}

impl ScenarioError {
    /// The dotted key the error is about, when it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }

    /// The 1-based line in the file, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            ScenarioError::Syntax { line, .. } | ScenarioError::Invalid { line, .. } => *line,
            _ => None,
        }
    }
}

fn line_part(line: Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

fn invalid_prefix(origin: &str, line: Option<usize>, set: Option<&str>) -> String {
    match (set, line) {
        (Some(s), _) => format!("{origin}: --set {s}: "),
        (None, Some(l)) => format!("{origin}:{l}: "),
        (None, None) => format!("{origin}: "),
    }
}

// ---------------------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------------------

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

        let simulation = build_simulation(&ctx, raw.simulation.unwrap_or_default())?;
        let water = build_water(&ctx, raw.water.unwrap_or_default())?;
        let wave = build_wave(&ctx, raw.wave.unwrap_or_default(), &wave_keys, base_dir)?;
        let buoy = build_buoy(&ctx, raw.buoy.unwrap_or_default(), &water, base_dir)?;
        let hydro = raw.hydro.unwrap_or_default();
        let hydro = HydroOptions {
            radiation: hydro.radiation.unwrap_or_default(),
            hydrostatics: hydro.hydrostatics.unwrap_or_default(),
        };
        let pto = build_pto(&ctx, raw.pto.unwrap_or_default())?;
        let frame = build_frame(&ctx, raw.frame.unwrap_or_default(), base_dir)?;

        let text = canonical_text(&ctx, &table)?;
        Ok(Scenario {
            simulation,
            water,
            wave,
            buoy,
            hydro,
            pto,
            frame,
            source: origin.map(Path::to_path_buf),
            text,
        })
    }

    /// Static-equilibrium draft of the buoy, m, from its mass, radius and the water
    /// density (sphere-cap hydrostatics). A mass at the hemisphere's limit floats at
    /// draft = radius.
    pub fn draft_m(&self) -> Result<f64> {
        let (r, m, rho) = (
            self.buoy.radius_m,
            self.buoy.mass_kg,
            self.water.density_kg_m3,
        );
        let limit = floating_limit_kg(r, rho);
        if m >= limit && m <= limit * (1.0 + LIMIT_TOLERANCE) {
            return Ok(r);
        }
        crate::hydro::hydrostatics::draft_for_mass_m(r, m, rho).map_err(|e| {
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

/// Relative tolerance on the floating limit (a mass equal to ρ·⅔πr³ is allowed).
const LIMIT_TOLERANCE: f64 = 1e-9;

/// The heaviest buoy a hemisphere of `radius_m` can float in water of `density_kg_m3`, kg.
fn floating_limit_kg(radius_m: f64, density_kg_m3: f64) -> f64 {
    density_kg_m3 * 2.0 / 3.0 * PI * radius_m.powi(3)
}

// ---------------------------------------------------------------------------------------
// Raw (file-shaped) structures
// ---------------------------------------------------------------------------------------

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    simulation: Option<RawSimulation>,
    water: Option<RawWater>,
    wave: Option<RawWave>,
    buoy: Option<RawBuoy>,
    hydro: Option<RawHydro>,
    pto: Option<RawPto>,
    frame: Option<RawFrame>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimulation {
    duration_s: Option<f64>,
    dt_s: Option<f64>,
    window_s: Option<f64>,
    ramp_s: Option<f64>,
    output_interval_s: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWater {
    depth_m: Option<Depth>,
    density_kg_m3: Option<f64>,
    gravity_m_s2: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum WaveKind {
    Still,
    Regular,
    Irregular,
    Measured,
}

impl WaveKind {
    fn name(self) -> &'static str {
        match self {
            WaveKind::Still => "still",
            WaveKind::Regular => "regular",
            WaveKind::Irregular => "irregular",
            WaveKind::Measured => "measured",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum SpectrumKind {
    PiersonMoskowitz,
    Jonswap,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWave {
    kind: Option<WaveKind>,
    height_m: Option<f64>,
    period_s: Option<f64>,
    frequency_rad_s: Option<f64>,
    spectrum: Option<SpectrumKind>,
    wind_speed_m_s: Option<f64>,
    significant_height_m: Option<f64>,
    peak_period_s: Option<f64>,
    gamma: Option<f64>,
    omega_min_rad_s: Option<f64>,
    omega_max_rad_s: Option<f64>,
    components: Option<usize>,
    seed: Option<u64>,
    elevation_csv: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBuoy {
    radius_m: Option<f64>,
    mass_kg: Option<f64>,
    initial_position_m: Option<f64>,
    initial_velocity_m_s: Option<f64>,
    drag_coefficient: Option<f64>,
    hydro_database: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHydro {
    radiation: Option<Radiation>,
    hydrostatics: Option<Hydrostatics>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPto {
    enabled: Option<bool>,
    pinion_radius_m: Option<f64>,
    gear_ratio: Option<f64>,
    flywheel_inertia_kg_m2: Option<f64>,
    load_coefficient: Option<f64>,
    backlash_m: Option<f64>,
    linear_damping_n_s_m: Option<f64>,
    brake: Option<RawBrake>,
    friction: Option<RawFriction>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBrake {
    breakaway_torque_n_m: Option<f64>,
    coulomb_torque_n_m: Option<f64>,
    velocity_coefficient_s_rad: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFriction {
    breakaway_force_n: Option<f64>,
    coulomb_force_n: Option<f64>,
    velocity_coefficient_s_m: Option<f64>,
    viscous_coefficient_n_s_m: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrame {
    tilt_deg: Option<f64>,
    tilt_final_deg: Option<f64>,
    tilt_ramp_start_s: Option<f64>,
    tilt_ramp_end_s: Option<f64>,
    urdf: Option<String>,
}

/// The keys a table allows, as serde sees them (so the list cannot drift from the structs).
fn allowed_keys(table: &str) -> &'static [&'static str] {
    match table {
        "" => fields_of::<RawScenario>(),
        "simulation" => fields_of::<RawSimulation>(),
        "water" => fields_of::<RawWater>(),
        "wave" => fields_of::<RawWave>(),
        "buoy" => fields_of::<RawBuoy>(),
        "hydro" => fields_of::<RawHydro>(),
        "pto" => fields_of::<RawPto>(),
        "pto.brake" => fields_of::<RawBrake>(),
        "pto.friction" => fields_of::<RawFriction>(),
        "frame" => fields_of::<RawFrame>(),
        _ => &[],
    }
}

/// The field names a derived `Deserialize` struct asks for.
fn fields_of<T: for<'de> Deserialize<'de>>() -> &'static [&'static str] {
    struct Grab<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Grab<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(
            self,
            _visitor: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("fields taken"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Grab(&mut fields));
    fields
}

// ---------------------------------------------------------------------------------------
// Error context: origin, key lines, overrides
// ---------------------------------------------------------------------------------------

/// One `--set` override.
#[derive(Debug, Clone)]
struct Override {
    /// As given on the command line.
    text: String,
    /// The dotted key, normalised (`wave.height_m`).
    key: String,
    /// Its segments.
    path: Vec<String>,
    /// The parsed value.
    value: toml::Value,
}

struct Ctx {
    origin: String,
    /// Line of every key written in the file, by dotted key.
    lines: BTreeMap<String, usize>,
    overrides: Vec<Override>,
}

impl Ctx {
    /// The last override that set `key`, a table containing it, or a key inside it.
    fn override_for(&self, key: &str) -> Option<&Override> {
        self.overrides.iter().rev().find(|o| {
            o.key == key
                || o.key.starts_with(&format!("{key}."))
                || key.starts_with(&format!("{}.", o.key))
        })
    }

    fn is_overridden(&self, key: &str) -> bool {
        self.overrides.iter().any(|o| o.key == key)
    }

    /// Line of `key` in the file, else of the nearest enclosing table written there.
    fn line_of(&self, key: &str) -> Option<usize> {
        let mut k = key;
        loop {
            if let Some(l) = self.lines.get(k) {
                return Some(*l);
            }
            match k.rfind('.') {
                Some(i) => k = &k[..i],
                None => return None,
            }
        }
    }

    fn err(&self, key: &str, message: impl Into<String>) -> ScenarioError {
        let set = self.override_for(key).map(|o| o.text.clone());
        let line = if set.is_some() {
            None
        } else {
            self.line_of(key)
        };
        ScenarioError::Invalid {
            origin: self.origin.clone(),
            line,
            key: key.to_string(),
            set,
            message: message.into(),
        }
    }

    /// Turns a deserialisation error at `key` into a message that says what was expected.
    fn serde_error(&self, key: &str, message: &str) -> ScenarioError {
        let message = one_line(message);
        if let Some(rest) = message.strip_prefix("unknown field `") {
            let unknown = rest.split('`').next().unwrap_or_default();
            let table = key.rfind('.').map(|i| &key[..i]).unwrap_or("");
            return self.err(key, unknown_key_message(table, unknown));
        }
        let message = message
            .replace("unknown variant", "unknown value")
            .replace("expected f64", "expected a number")
            .replace("expected usize", "expected a whole number ≥ 0")
            .replace("expected u64", "expected a whole number ≥ 0")
            .replace("expected a borrowed string", "expected a string");
        let message = match message.find("expected struct Raw") {
            Some(i) => format!("{}expected a table", &message[..i]),
            None => message,
        };
        self.err(key, message)
    }
}

/// Unit suffixes used in key names, longest first within a family.
const UNIT_SUFFIXES: &[&str] = &[
    "n_s_m", "rad_s", "kg_m3", "kg_m2", "m_s2", "s_rad", "n_m", "s_m", "m_s", "deg", "kg", "m",
    "s", "n",
];

/// A key without its unit suffix (`height_m` → `height`), when it has one.
fn key_base(key: &str) -> Option<&str> {
    UNIT_SUFFIXES
        .iter()
        .filter_map(|u| key.strip_suffix(u).and_then(|b| b.strip_suffix('_')))
        .filter(|b| !b.is_empty())
        .min_by_key(|b| b.len())
}

fn unknown_key_message(table: &str, unknown: &str) -> String {
    let allowed = allowed_keys(table);
    let list = allowed.join(", ");
    let mut msg = if table.is_empty() {
        format!("unknown section `{unknown}`; a scenario has the tables {list}")
    } else {
        format!("unknown key `{unknown}` in [{table}]; the keys allowed there are {list}")
    };
    let by_base = allowed
        .iter()
        .find(|k| key_base(k).is_some_and(|b| b == unknown));
    let wrong_unit = allowed.iter().find(|k| {
        key_base(k)
            .is_some_and(|b| unknown.len() > b.len() + 1 && unknown.starts_with(&format!("{b}_")))
    });
    if let Some(k) = by_base {
        msg.push_str(&format!(" (missing unit: did you mean {k}?)"));
    } else if let Some(k) = wrong_unit {
        msg.push_str(&format!(
            " (wrong unit: did you mean {k}? values are in SI units)"
        ));
    } else if let Some(k) = allowed
        .iter()
        .filter(|k| edit_distance(k, unknown) <= 2)
        .min_by_key(|k| edit_distance(k, unknown))
    {
        msg.push_str(&format!(" (did you mean {k}?)"));
    }
    msg
}

/// Levenshtein distance (for "did you mean" on typos).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// 1-based line of a byte offset.
fn line_of_offset(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// Line of every key written in the text, by dotted key.
fn key_lines(text: &str) -> BTreeMap<String, usize> {
    fn walk(
        text: &str,
        table: &dyn toml_edit::TableLike,
        prefix: &str,
        out: &mut BTreeMap<String, usize>,
    ) {
        for (k, item) in table.iter() {
            let dotted = if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            };
            if let Some(span) = table.get_key_value(k).and_then(|(key, _)| key.span()) {
                out.entry(dotted.clone())
                    .or_insert_with(|| line_of_offset(text, span.start));
            }
            if let Some(sub) = item.as_table_like() {
                walk(text, sub, &dotted, out);
            }
        }
    }
    let mut out = BTreeMap::new();
    if let Ok(doc) = toml_edit::ImDocument::parse(text) {
        walk(text, doc.as_table(), "", &mut out);
    }
    out
}

/// Collapses a multi-line parser message to one line.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

// ---------------------------------------------------------------------------------------
// Overrides
// ---------------------------------------------------------------------------------------

/// Keys holding paths: a relative path given with `--set` is made absolute against the
/// current directory.
const PATH_KEYS: &[&str] = &["buoy.hydro_database", "wave.elevation_csv", "frame.urdf"];

/// Keys of which at most one may be given: setting one with `--set` drops the others that
/// the file gave.
const EXCLUSIVE: &[(&str, &[&str])] = &[
    ("wave.period_s", &["wave.frequency_rad_s"]),
    ("wave.frequency_rad_s", &["wave.period_s"]),
    (
        "wave.wind_speed_m_s",
        &["wave.significant_height_m", "wave.peak_period_s"],
    ),
    ("wave.significant_height_m", &["wave.wind_speed_m_s"]),
    ("wave.peak_period_s", &["wave.wind_speed_m_s"]),
];

fn parse_override(origin: &str, text: &str) -> Result<Override> {
    let bad = |message: &str| ScenarioError::Override {
        origin: origin.to_string(),
        text: text.to_string(),
        message: message.to_string(),
    };
    let Some((key, value)) = text.split_once('=') else {
        return Err(bad(
            "expected dotted.key=value (e.g. wave.height_m=0.1); there is no `=`",
        ));
    };
    let path: Vec<String> = key.split('.').map(|s| s.trim().to_string()).collect();
    if path.iter().any(String::is_empty) {
        return Err(bad(
            "expected dotted.key=value (e.g. pto.brake.coulomb_torque_n_m=0.1); the key has an empty part",
        ));
    }
    let value = value.trim();
    if value.is_empty() {
        return Err(bad(
            "expected dotted.key=value; there is no value after `=`",
        ));
    }
    let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    Ok(Override {
        text: text.to_string(),
        key: path.join("."),
        path,
        value: parsed,
    })
}

fn apply_override(ctx: &Ctx, table: &mut toml::Table, ov: &Override) -> Result<()> {
    let mut value = ov.value.clone();
    if PATH_KEYS.contains(&ov.key.as_str()) {
        if let toml::Value::String(s) = &value {
            let p = Path::new(s);
            if p.is_relative() {
                if let Ok(cwd) = std::env::current_dir() {
                    value = toml::Value::String(cwd.join(p).display().to_string());
                }
            }
        }
    }
    let Some((last, parents)) = ov.path.split_last() else {
        return Ok(());
    };
    let cur = descend(ctx, table, parents, ov)?;
    cur.insert(last.clone(), value);

    if let Some((_, partners)) = EXCLUSIVE.iter().find(|(k, _)| *k == ov.key) {
        for partner in partners.iter() {
            if ctx.is_overridden(partner) {
                continue;
            }
            let segs: Vec<String> = partner.split('.').map(str::to_string).collect();
            if let Some((last, parents)) = segs.split_last() {
                if let Ok(t) = descend(ctx, table, parents, ov) {
                    t.remove(last);
                }
            }
        }
    }
    Ok(())
}

/// The table at `parents`, created as needed.
fn descend<'t>(
    ctx: &Ctx,
    table: &'t mut toml::Table,
    parents: &[String],
    ov: &Override,
) -> Result<&'t mut toml::Table> {
    let mut cur = table;
    let mut walked: Vec<&str> = Vec::new();
    for seg in parents {
        walked.push(seg);
        let entry = cur
            .entry(seg.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(ScenarioError::Override {
                    origin: ctx.origin.clone(),
                    text: ov.text.clone(),
                    message: format!(
                        "`{}` is a value, not a table, so it has no key `{}`",
                        walked.join("."),
                        ov.key
                    ),
                })
            }
        };
    }
    Ok(cur)
}

fn canonical_text(ctx: &Ctx, table: &toml::Table) -> Result<String> {
    let body = toml::to_string(table).map_err(|e| ScenarioError::Syntax {
        origin: ctx.origin.clone(),
        line: None,
        message: format!("cannot write the scenario back as TOML: {e}"),
    })?;
    let mut out = format!("# wec-twin scenario as run, from {}\n", ctx.origin);
    if ctx.overrides.is_empty() {
        out.push_str("# overrides: none\n");
    } else {
        for o in &ctx.overrides {
            out.push_str(&format!("# --set {}\n", o.text.replace('\n', " ")));
        }
    }
    out.push('\n');
    out.push_str(&body);
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Validation
// ---------------------------------------------------------------------------------------

fn required(ctx: &Ctx, key: &str, v: Option<f64>, what: &str) -> Result<f64> {
    v.ok_or_else(|| ctx.err(key, format!("missing required key: expected {what}")))
}

/// A finite number > 0.
fn positive(ctx: &Ctx, key: &str, v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(key, format!("expected {what}, a number > 0; got {v}")))
    }
}

/// A finite number ≥ 0.
fn non_negative(ctx: &Ctx, key: &str, v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(key, format!("expected {what}, a number ≥ 0; got {v}")))
    }
}

/// Any finite number.
fn finite(ctx: &Ctx, key: &str, v: f64, what: &str) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx.err(key, format!("expected {what}, a finite number; got {v}")))
    }
}

fn build_simulation(ctx: &Ctx, raw: RawSimulation) -> Result<Simulation> {
    const D: &str = "simulation.duration_s";
    const DT: &str = "simulation.dt_s";
    const W: &str = "simulation.window_s";
    let duration_s = required(ctx, D, raw.duration_s, "the run length in s, a number > 0")?;
    let duration_s = positive(ctx, D, duration_s, "the run length in s")?;
    let dt_s = required(ctx, DT, raw.dt_s, "the time step in s, a number > 0")?;
    let dt_s = positive(ctx, DT, dt_s, "the time step in s")?;
    if dt_s > MAX_DT_S {
        return Err(ctx.err(
            DT,
            format!(
                "{dt_s} s is too large for stability: the explicit parts of the model need \
                 dt_s ≤ {MAX_DT_S} s"
            ),
        ));
    }
    if dt_s > duration_s {
        return Err(ctx.err(
            DT,
            format!("the time step {dt_s} s is longer than the run (duration_s = {duration_s} s); expected dt_s ≤ duration_s"),
        ));
    }
    let window_s = required(
        ctx,
        W,
        raw.window_s,
        "the steady-state window in s, 0 < window_s ≤ duration_s",
    )?;
    let window_s = positive(ctx, W, window_s, "the steady-state window in s")?;
    if window_s > duration_s {
        return Err(ctx.err(
            W,
            format!(
                "the window of {window_s} s is longer than the run (duration_s = {duration_s} s); \
                 expected 0 < window_s ≤ duration_s"
            ),
        ));
    }
    let ramp_s = non_negative(
        ctx,
        "simulation.ramp_s",
        raw.ramp_s.unwrap_or(10.0),
        "the wave ramp length in s",
    )?;
    const OUT: &str = "simulation.output_interval_s";
    let output_interval_s = positive(
        ctx,
        OUT,
        raw.output_interval_s.unwrap_or(0.01),
        "the output sampling interval in s",
    )?;
    if output_interval_s < dt_s {
        return Err(ctx.err(
            OUT,
            format!(
                "the output interval {output_interval_s} s is shorter than the time step \
                 (dt_s = {dt_s} s); expected output_interval_s ≥ dt_s"
            ),
        ));
    }
    Ok(Simulation {
        duration_s,
        dt_s,
        window_s,
        ramp_s,
        output_interval_s,
    })
}

fn build_water(ctx: &Ctx, raw: RawWater) -> Result<Water> {
    let default = Water::default();
    let depth_m = match raw.depth_m.unwrap_or(default.depth_m) {
        Depth::Finite(d) => Depth::Finite(positive(
            ctx,
            "water.depth_m",
            d,
            "the water depth in m (or \"inf\" for deep water)",
        )?),
        Depth::Infinite => Depth::Infinite,
    };
    Ok(Water {
        depth_m,
        density_kg_m3: positive(
            ctx,
            "water.density_kg_m3",
            raw.density_kg_m3.unwrap_or(default.density_kg_m3),
            "the water density in kg/m³",
        )?,
        gravity_m_s2: positive(
            ctx,
            "water.gravity_m_s2",
            raw.gravity_m_s2.unwrap_or(default.gravity_m_s2),
            "the gravitational acceleration in m/s²",
        )?,
    })
}

/// Keys that a wave of each kind uses (besides `kind`).
fn wave_keys_for(kind: WaveKind, spectrum: Option<SpectrumKind>) -> &'static [&'static str] {
    match (kind, spectrum) {
        (WaveKind::Still, _) => &[],
        (WaveKind::Regular, _) => &["height_m", "period_s", "frequency_rad_s"],
        (WaveKind::Irregular, Some(SpectrumKind::Jonswap)) => &[
            "spectrum",
            "significant_height_m",
            "peak_period_s",
            "gamma",
            "omega_min_rad_s",
            "omega_max_rad_s",
            "components",
            "seed",
        ],
        (WaveKind::Irregular, _) => &[
            "spectrum",
            "wind_speed_m_s",
            "significant_height_m",
            "peak_period_s",
            "omega_min_rad_s",
            "omega_max_rad_s",
            "components",
            "seed",
        ],
        (WaveKind::Measured, _) => &["elevation_csv"],
    }
}

fn resolve_path(base_dir: Option<&Path>, p: &str) -> PathBuf {
    let p = Path::new(p);
    match base_dir {
        Some(dir) if p.is_relative() => dir.join(p),
        _ => p.to_path_buf(),
    }
}

fn build_wave(
    ctx: &Ctx,
    raw: RawWave,
    present: &BTreeSet<String>,
    base_dir: Option<&Path>,
) -> Result<Wave> {
    let Some(kind) = raw.kind else {
        return Err(ctx.err(
            "wave.kind",
            "missing required key: expected one of \"still\", \"regular\", \"irregular\", \"measured\"",
        ));
    };
    // Keys that do not apply to the kind are an error in a file; when the kind (or the
    // spectrum) was changed with --set, the file's now-irrelevant keys are ignored.
    if !ctx.is_overridden("wave.kind") && !ctx.is_overridden("wave.spectrum") {
        let used = wave_keys_for(kind, raw.spectrum);
        // The first such key in the file (keys from --set after those of the file).
        let extra = present
            .iter()
            .filter(|k| k.as_str() != "kind" && !used.contains(&k.as_str()))
            .min_by_key(|k| {
                ctx.lines
                    .get(&format!("wave.{k}"))
                    .copied()
                    .unwrap_or(usize::MAX)
            });
        if let Some(extra) = extra {
            let what = if used.is_empty() {
                "no key but kind".to_string()
            } else {
                used.join(", ")
            };
            let kind_text = match (kind, raw.spectrum) {
                (WaveKind::Irregular, Some(SpectrumKind::Jonswap)) => {
                    "kind = \"irregular\" with spectrum = \"jonswap\"".to_string()
                }
                (WaveKind::Irregular, _) => {
                    "kind = \"irregular\" with spectrum = \"pierson-moskowitz\"".to_string()
                }
                _ => format!("kind = \"{}\"", kind.name()),
            };
            return Err(ctx.err(
                &format!("wave.{extra}"),
                format!("`{extra}` does not apply to a wave of {kind_text}, which takes {what}"),
            ));
        }
    }
    match kind {
        WaveKind::Still => Ok(Wave::Still),
        WaveKind::Regular => {
            let height_m = required(
                ctx,
                "wave.height_m",
                raw.height_m,
                "the wave height in m (crest to trough), a number > 0",
            )?;
            let height_m = positive(ctx, "wave.height_m", height_m, "the wave height in m")?;
            let frequency_rad_s = match (raw.period_s, raw.frequency_rad_s) {
                (Some(_), Some(_)) => {
                    return Err(ctx.err(
                        "wave.period_s",
                        "a regular wave takes exactly one of period_s and frequency_rad_s; both are given",
                    ))
                }
                (None, None) => {
                    return Err(ctx.err(
                        "wave.frequency_rad_s",
                        "a regular wave needs exactly one of period_s (s) and frequency_rad_s (rad/s); neither is given",
                    ))
                }
                (Some(t), None) => 2.0 * PI / positive(ctx, "wave.period_s", t, "the wave period in s")?,
                (None, Some(w)) => positive(
                    ctx,
                    "wave.frequency_rad_s",
                    w,
                    "the angular frequency in rad/s",
                )?,
            };
            Ok(Wave::Regular {
                height_m,
                frequency_rad_s,
            })
        }
        WaveKind::Irregular => {
            let spectrum = build_spectrum(ctx, &raw)?;
            const LO: &str = "wave.omega_min_rad_s";
            let omega_min_rad_s = positive(
                ctx,
                LO,
                raw.omega_min_rad_s.unwrap_or(1.5),
                "the lower band edge in rad/s",
            )?;
            let omega_max_rad_s = positive(
                ctx,
                "wave.omega_max_rad_s",
                raw.omega_max_rad_s.unwrap_or(4.0),
                "the upper band edge in rad/s",
            )?;
            if omega_min_rad_s >= omega_max_rad_s {
                return Err(ctx.err(
                    LO,
                    format!(
                        "empty frequency band: omega_min_rad_s = {omega_min_rad_s} is not below \
                         omega_max_rad_s = {omega_max_rad_s}; expected omega_min_rad_s < omega_max_rad_s"
                    ),
                ));
            }
            let components = raw.components.unwrap_or(200);
            if components == 0 {
                return Err(ctx.err(
                    "wave.components",
                    "expected the number of wave components, a whole number ≥ 1; got 0",
                ));
            }
            Ok(Wave::Irregular {
                spectrum,
                omega_min_rad_s,
                omega_max_rad_s,
                components,
                seed: raw.seed.unwrap_or(1),
            })
        }
        WaveKind::Measured => {
            let Some(csv) = raw.elevation_csv.filter(|s| !s.trim().is_empty()) else {
                return Err(ctx.err(
                    "wave.elevation_csv",
                    "missing required key for kind = \"measured\": expected the path of the elevation CSV (relative to the scenario file's folder)",
                ));
            };
            Ok(Wave::Measured {
                elevation_csv: resolve_path(base_dir, &csv),
            })
        }
    }
}

fn build_spectrum(ctx: &Ctx, raw: &RawWave) -> Result<SpectrumSpec> {
    const HS: &str = "wave.significant_height_m";
    const TP: &str = "wave.peak_period_s";
    let hs = |v: f64| positive(ctx, HS, v, "the significant wave height in m");
    let tp = |v: f64| positive(ctx, TP, v, "the peak period in s");
    match raw.spectrum.unwrap_or(SpectrumKind::PiersonMoskowitz) {
        SpectrumKind::PiersonMoskowitz => {
            match (
                raw.wind_speed_m_s,
                raw.significant_height_m,
                raw.peak_period_s,
            ) {
                (Some(_), Some(_), _) | (Some(_), _, Some(_)) => Err(ctx.err(
                    "wave.wind_speed_m_s",
                    "a Pierson–Moskowitz spectrum takes either wind_speed_m_s or \
                     significant_height_m with peak_period_s, not both",
                )),
                (Some(v), None, None) => Ok(SpectrumSpec::PiersonMoskowitzWind {
                    wind_speed_m_s: positive(
                        ctx,
                        "wave.wind_speed_m_s",
                        v,
                        "the wind speed at 19.4 m in m/s",
                    )?,
                }),
                (None, None, None) => Ok(SpectrumSpec::PiersonMoskowitzWind {
                    wind_speed_m_s: 3.0,
                }),
                (None, Some(h), Some(t)) => Ok(SpectrumSpec::PiersonMoskowitz {
                    significant_height_m: hs(h)?,
                    peak_period_s: tp(t)?,
                }),
                (None, Some(_), None) => Err(ctx.err(
                    TP,
                    "missing key: a Pierson–Moskowitz spectrum given by significant_height_m \
                     also needs peak_period_s (s)",
                )),
                (None, None, Some(_)) => Err(ctx.err(
                    HS,
                    "missing key: a Pierson–Moskowitz spectrum given by peak_period_s also \
                     needs significant_height_m (m)",
                )),
            }
        }
        SpectrumKind::Jonswap => {
            let h = required(
                ctx,
                HS,
                raw.significant_height_m,
                "the significant wave height in m for a JONSWAP spectrum",
            )?;
            let t = required(
                ctx,
                TP,
                raw.peak_period_s,
                "the peak period in s for a JONSWAP spectrum",
            )?;
            let gamma = raw.gamma.unwrap_or(3.3);
            if !(gamma.is_finite() && gamma >= 1.0) {
                return Err(ctx.err(
                    "wave.gamma",
                    format!(
                        "expected the JONSWAP peak enhancement factor, a number ≥ 1; got {gamma}"
                    ),
                ));
            }
            Ok(SpectrumSpec::Jonswap {
                significant_height_m: hs(h)?,
                peak_period_s: tp(t)?,
                gamma,
            })
        }
    }
}

fn build_buoy(ctx: &Ctx, raw: RawBuoy, water: &Water, base_dir: Option<&Path>) -> Result<Buoy> {
    const M: &str = "buoy.mass_kg";
    let radius_m = positive(
        ctx,
        "buoy.radius_m",
        raw.radius_m.unwrap_or(0.6),
        "the buoy radius in m",
    )?;
    let mass_kg = required(ctx, M, raw.mass_kg, "the buoy mass in kg, a number > 0")?;
    let mass_kg = positive(ctx, M, mass_kg, "the buoy mass in kg")?;
    let rho = water.density_kg_m3;
    let limit = floating_limit_kg(radius_m, rho);
    if mass_kg > limit * (1.0 + LIMIT_TOLERANCE) {
        return Err(ctx.err(
            M,
            format!(
                "{mass_kg} kg would sink the buoy: a hemisphere of radius {radius_m} m displaces \
                 at most {limit:.2} kg of water at {rho} kg/m³; expected 0 < mass_kg ≤ {limit:.2}"
            ),
        ));
    }
    Ok(Buoy {
        radius_m,
        mass_kg,
        initial_position_m: finite(
            ctx,
            "buoy.initial_position_m",
            raw.initial_position_m.unwrap_or(0.0),
            "the initial displacement from equilibrium in m",
        )?,
        initial_velocity_m_s: finite(
            ctx,
            "buoy.initial_velocity_m_s",
            raw.initial_velocity_m_s.unwrap_or(0.0),
            "the initial velocity in m/s",
        )?,
        drag_coefficient: non_negative(
            ctx,
            "buoy.drag_coefficient",
            raw.drag_coefficient.unwrap_or(0.0),
            "the Morison drag coefficient",
        )?,
        hydro_database: match raw.hydro_database {
            Some(p) if p.trim().is_empty() => {
                return Err(ctx.err(
                    "buoy.hydro_database",
                    "expected the path of the hydrodynamic database; got an empty string",
                ))
            }
            Some(p) => Some(resolve_path(base_dir, &p)),
            None => None,
        },
    })
}

fn build_pto(ctx: &Ctx, raw: RawPto) -> Result<Pto> {
    let d = Pto::default();
    let brake = raw.brake.unwrap_or_default();
    let friction = raw.friction.unwrap_or_default();
    Ok(Pto {
        enabled: raw.enabled.unwrap_or(d.enabled),
        pinion_radius_m: positive(
            ctx,
            "pto.pinion_radius_m",
            raw.pinion_radius_m.unwrap_or(d.pinion_radius_m),
            "the pinion pitch radius in m",
        )?,
        gear_ratio: positive(
            ctx,
            "pto.gear_ratio",
            raw.gear_ratio.unwrap_or(d.gear_ratio),
            "the gear ratio",
        )?,
        flywheel_inertia_kg_m2: positive(
            ctx,
            "pto.flywheel_inertia_kg_m2",
            raw.flywheel_inertia_kg_m2
                .unwrap_or(d.flywheel_inertia_kg_m2),
            "the flywheel inertia in kg·m²",
        )?,
        load_coefficient: non_negative(
            ctx,
            "pto.load_coefficient",
            raw.load_coefficient.unwrap_or(d.load_coefficient),
            "the load coefficient R_u in N·m·s/rad",
        )?,
        backlash_m: non_negative(
            ctx,
            "pto.backlash_m",
            raw.backlash_m.unwrap_or(d.backlash_m),
            "the gear backlash in m",
        )?,
        linear_damping_n_s_m: raw
            .linear_damping_n_s_m
            .map(|c| {
                non_negative(
                    ctx,
                    "pto.linear_damping_n_s_m",
                    c,
                    "the linear damper coefficient in N·s/m",
                )
            })
            .transpose()?,
        brake: Brake {
            breakaway_torque_n_m: non_negative(
                ctx,
                "pto.brake.breakaway_torque_n_m",
                brake
                    .breakaway_torque_n_m
                    .unwrap_or(d.brake.breakaway_torque_n_m),
                "the brake break-away torque in N·m",
            )?,
            coulomb_torque_n_m: non_negative(
                ctx,
                "pto.brake.coulomb_torque_n_m",
                brake
                    .coulomb_torque_n_m
                    .unwrap_or(d.brake.coulomb_torque_n_m),
                "the brake Coulomb torque in N·m",
            )?,
            velocity_coefficient_s_rad: non_negative(
                ctx,
                "pto.brake.velocity_coefficient_s_rad",
                brake
                    .velocity_coefficient_s_rad
                    .unwrap_or(d.brake.velocity_coefficient_s_rad),
                "the brake velocity coefficient in s/rad",
            )?,
        },
        friction: Friction {
            breakaway_force_n: non_negative(
                ctx,
                "pto.friction.breakaway_force_n",
                friction
                    .breakaway_force_n
                    .unwrap_or(d.friction.breakaway_force_n),
                "the shaft break-away force in N",
            )?,
            coulomb_force_n: non_negative(
                ctx,
                "pto.friction.coulomb_force_n",
                friction
                    .coulomb_force_n
                    .unwrap_or(d.friction.coulomb_force_n),
                "the shaft Coulomb force in N",
            )?,
            velocity_coefficient_s_m: non_negative(
                ctx,
                "pto.friction.velocity_coefficient_s_m",
                friction
                    .velocity_coefficient_s_m
                    .unwrap_or(d.friction.velocity_coefficient_s_m),
                "the shaft friction velocity coefficient in s/m",
            )?,
            viscous_coefficient_n_s_m: non_negative(
                ctx,
                "pto.friction.viscous_coefficient_n_s_m",
                friction
                    .viscous_coefficient_n_s_m
                    .unwrap_or(d.friction.viscous_coefficient_n_s_m),
                "the shaft viscous coefficient in N·s/m",
            )?,
        },
    })
}

fn build_frame(ctx: &Ctx, raw: RawFrame, base_dir: Option<&Path>) -> Result<Frame> {
    let tilt_deg = raw.tilt_deg.unwrap_or(0.0);
    for (key, v) in [
        ("frame.tilt_deg", Some(tilt_deg)),
        ("frame.tilt_final_deg", raw.tilt_final_deg),
    ] {
        let Some(v) = v else { continue };
        if !(v.is_finite() && (0.0..90.0).contains(&v)) {
            return Err(ctx.err(
                key,
                format!(
                    "expected the frame tilt from the vertical in degrees, 0 ≤ {} < 90 \
                     (the rig's mechanical limit is 15); got {v}",
                    key.trim_start_matches("frame.")
                ),
            ));
        }
    }
    let start = raw.tilt_ramp_start_s.unwrap_or(0.0);
    let end = raw.tilt_ramp_end_s.unwrap_or(start);
    if raw.tilt_final_deg.is_some()
        && !(start.is_finite() && end.is_finite() && start >= 0.0 && end > start)
    {
        return Err(ctx.err(
            "frame.tilt_ramp_end_s",
            format!(
                "a tilt profile needs 0 ≤ frame.tilt_ramp_start_s < frame.tilt_ramp_end_s; got {start} and {end}"
            ),
        ));
    }
    let urdf = match raw.urdf {
        Some(p) if p.trim().is_empty() => {
            return Err(ctx.err(
                "frame.urdf",
                "expected the path of a URDF file; got an empty string",
            ))
        }
        Some(p) => Some(resolve_path(base_dir, &p)),
        None => None,
    };
    Ok(Frame {
        tilt_deg,
        tilt_final_deg: raw.tilt_final_deg,
        tilt_ramp_start_s: start,
        tilt_ramp_end_s: end,
        urdf,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allowed_keys_come_from_the_structs() {
        assert_eq!(
            allowed_keys("frame"),
            &[
                "tilt_deg",
                "tilt_final_deg",
                "tilt_ramp_start_s",
                "tilt_ramp_end_s",
                "urdf"
            ]
        );
        assert!(allowed_keys("wave").contains(&"frequency_rad_s"));
        assert!(allowed_keys("pto").contains(&"brake"));
        assert_eq!(allowed_keys("").len(), 7);
    }

    #[test]
    fn key_base_strips_the_unit() {
        assert_eq!(key_base("height_m"), Some("height"));
        assert_eq!(key_base("frequency_rad_s"), Some("frequency"));
        assert_eq!(
            key_base("viscous_coefficient_n_s_m"),
            Some("viscous_coefficient")
        );
        assert_eq!(
            key_base("velocity_coefficient_s_m"),
            Some("velocity_coefficient")
        );
        assert_eq!(key_base("density_kg_m3"), Some("density"));
        assert_eq!(key_base("gravity_m_s2"), Some("gravity"));
        assert_eq!(key_base("omega_min_rad_s"), Some("omega_min"));
        assert_eq!(key_base("load_coefficient"), None);
    }

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("height_m", "hieght_m"), 2);
        assert_eq!(edit_distance("abc", "abc"), 0);
        assert_eq!(edit_distance("", "ab"), 2);
    }
}
