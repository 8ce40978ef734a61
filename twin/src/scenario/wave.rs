//! The incident wave (`[wave]`): still water, regular, irregular from a spectrum, or a
//! measured record; the keys each kind takes.

use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::ctx::{positive, required, resolve_path, Ctx};
use super::raw::{RawWave, SpectrumKind, WaveKind};
use super::Result;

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

/// A wave spectrum (`wave.spectrum` with its parameters): the physics' own type.
pub use crate::waves::Spectrum as SpectrumSpec;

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

/// The wave of a `[wave]` table; `present` are the keys the table holds (from the file
/// and from `--set`).
pub(super) fn build_wave(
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
        reject_foreign_keys(ctx, kind, raw.spectrum, present)?;
    }
    match kind {
        WaveKind::Still => Ok(Wave::Still),
        WaveKind::Regular => build_regular(ctx, &raw),
        WaveKind::Irregular => build_irregular(ctx, &raw),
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

/// Rejects the first key of the table (in file order, keys from `--set` last) that a wave
/// of `kind` (and `spectrum`) does not take.
fn reject_foreign_keys(
    ctx: &Ctx,
    kind: WaveKind,
    spectrum: Option<SpectrumKind>,
    present: &BTreeSet<String>,
) -> Result<()> {
    let used = wave_keys_for(kind, spectrum);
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
        let kind_text = match (kind, spectrum) {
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
    Ok(())
}

/// A regular wave: its height and one of period or frequency.
fn build_regular(ctx: &Ctx, raw: &RawWave) -> Result<Wave> {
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

/// An irregular sea: the spectrum, the frequency band and its discretisation.
fn build_irregular(ctx: &Ctx, raw: &RawWave) -> Result<Wave> {
    let spectrum = build_spectrum(ctx, raw)?;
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

/// The spectrum of an irregular wave (`wave.spectrum` and its parameters).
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
