//! The error context of a scenario being read (origin, key lines, overrides) and the
//! checks every value goes through.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::error::{one_line, ScenarioError};
use super::keys::unknown_key_message;
use super::overrides::Override;
use super::Result;

/// What an error message needs to know: where the text came from, where each key is
/// written, and which keys were set with `--set`.
pub(super) struct Ctx {
    /// The file, or `<scenario>`.
    pub(super) origin: String,
    /// Line of every key written in the file, by dotted key.
    pub(super) lines: BTreeMap<String, usize>,
    /// The `--set` overrides applied so far, in order.
    pub(super) overrides: Vec<Override>,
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

    /// Whether an override set exactly `key`.
    pub(super) fn is_overridden(&self, key: &str) -> bool {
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

    /// An error about `key`, naming the override it came from or else its line.
    pub(super) fn err(&self, key: &str, message: impl Into<String>) -> ScenarioError {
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
    pub(super) fn serde_error(&self, key: &str, message: &str) -> ScenarioError {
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

/// A required value: `what` says what was expected when it is missing.
pub(super) fn required(ctx: &Ctx, key: &str, v: Option<f64>, what: &str) -> Result<f64> {
    v.ok_or_else(|| ctx.err(key, format!("missing required key: expected {what}")))
}

/// A finite number > 0.
pub(super) fn positive(ctx: &Ctx, key: &str, v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(key, format!("expected {what}, a number > 0; got {v}")))
    }
}

/// A finite number ≥ 0.
pub(super) fn non_negative(ctx: &Ctx, key: &str, v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(key, format!("expected {what}, a number ≥ 0; got {v}")))
    }
}

/// Any finite number.
pub(super) fn finite(ctx: &Ctx, key: &str, v: f64, what: &str) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx.err(key, format!("expected {what}, a finite number; got {v}")))
    }
}

/// A path written in the file, resolved against the folder of the scenario file (when
/// there is one).
pub(super) fn resolve_path(base_dir: Option<&Path>, p: &str) -> PathBuf {
    let p = Path::new(p);
    let joined = match base_dir {
        Some(dir) if p.is_relative() => dir.join(p),
        _ => p.to_path_buf(),
    };
    // A path relative to a built-in scenario names a built-in file: in its canonical form.
    crate::builtin::normalise(&joined)
}
