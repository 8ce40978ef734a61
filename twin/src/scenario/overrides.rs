//! `--set dotted.key=value` overrides: parsing, applying them to the parsed table, and the
//! canonical text of the scenario as run.

use std::path::Path;

use super::ctx::Ctx;
use super::error::ScenarioError;
use super::Result;

/// One `--set` override.
#[derive(Debug, Clone)]
pub(super) struct Override {
    /// As given on the command line.
    pub(super) text: String,
    /// The dotted key, normalised (`wave.height_m`).
    pub(super) key: String,
    /// Its segments.
    pub(super) path: Vec<String>,
    /// The parsed value.
    pub(super) value: toml::Value,
}

/// Keys holding paths: a relative path given with `--set` is made absolute against the
/// current directory.
pub const PATH_KEYS: &[&str] = &[
    "buoy.hydro_database",
    "buoy.mesh",
    "wave.elevation_csv",
    "frame.urdf",
];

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

/// Parses one `--set dotted.key=value`.
pub(super) fn parse_override(origin: &str, text: &str) -> Result<Override> {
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

/// Writes an override into the table; a relative path becomes absolute against the current
/// directory, and keys exclusive with the one set are dropped from what the file gave.
pub(super) fn apply_override(ctx: &Ctx, table: &mut toml::Table, ov: &Override) -> Result<()> {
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

/// The scenario as run: the table re-serialised under a header naming the origin and the
/// overrides.
pub(super) fn canonical_text(ctx: &Ctx, table: &toml::Table) -> Result<String> {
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
