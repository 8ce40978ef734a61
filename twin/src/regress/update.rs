//! `--update`: the case file's expected values rewritten in place, comments, order and
//! layout kept (toml_edit).

use std::path::Path;
use std::str::FromStr;

use toml_edit::{DocumentMut, InlineTable, Item, Value};

use super::figures::FigureValue;
use super::{RegressError, Result};

/// A figure's new expected value.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureUpdate {
    /// The TOML keys of its item ([`super::Figure::key_path`]).
    pub key_path: Vec<String>,
    /// The value to record.
    pub value: FigureValue,
}

/// A number as TOML writes it: integers as integers, floats in the shortest form that
/// reads back to the same bits (`80.94136117760418`, `4.0`, `1e-20`, `nan`).
fn toml_number(v: FigureValue) -> String {
    let x = v.value;
    if v.integer && x.fract() == 0.0 && x.abs() < 9.0e15 {
        format!("{}", x as i64)
    } else if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        // Debug of f64 is the shortest round-trip form and keeps a `.0` or an exponent,
        // both valid TOML floats.
        format!("{x:?}")
    }
}

/// `slot` set to `new`, keeping the spaces and comment around it.
fn replace_keeping_decor(slot: &mut Value, mut new: Value) {
    *new.decor_mut() = slot.decor().clone();
    *slot = new;
}

/// The text of a case with `updates` written in: each item a number is replaced, a
/// `{ value = …, … }` gets its `value` replaced (or inserted first when missing). Every
/// other byte of the text is kept.
pub fn update_case_text(path: &Path, text: &str, updates: &[FigureUpdate]) -> Result<String> {
    let mut doc = DocumentMut::from_str(text)
        .map_err(|e| RegressError::new(path, None, format!("not valid TOML: {}", e.message())))?;
    for u in updates {
        let new = Value::from_str(&toml_number(u.value)).map_err(|e| {
            RegressError::new(path, None, format!("cannot write {:?}: {e}", u.value.value))
        })?;
        let missing = || {
            RegressError::new(
                path,
                None,
                format!("the case has no item {}", u.key_path.join(".")),
            )
        };
        let (last, parents) = u.key_path.split_last().ok_or_else(missing)?;
        let mut table = doc.as_table_mut() as &mut dyn toml_edit::TableLike;
        for k in parents {
            table = table
                .get_mut(k)
                .and_then(Item::as_table_like_mut)
                .ok_or_else(missing)?;
        }
        let item = table.get_mut(last).ok_or_else(missing)?;
        match item {
            Item::Value(Value::InlineTable(inline)) => {
                if let Some(slot) = inline.get_mut("value") {
                    replace_keeping_decor(slot, new);
                } else {
                    // Inline tables hold no comments: rebuilt with `value` first.
                    let mut rebuilt = InlineTable::new();
                    rebuilt.insert("value", new);
                    for (k, v) in inline.iter() {
                        let mut v = v.clone();
                        v.decor_mut().clear();
                        rebuilt.insert(k, v);
                    }
                    rebuilt.fmt();
                    *rebuilt.decor_mut() = inline.decor().clone();
                    *inline = rebuilt;
                }
            }
            Item::Value(slot) => replace_keeping_decor(slot, new),
            Item::Table(t) => match t.get_mut("value").and_then(Item::as_value_mut) {
                Some(slot) => replace_keeping_decor(slot, new),
                None => {
                    t.insert("value", Item::Value(new));
                }
            },
            _ => return Err(missing()),
        }
    }
    Ok(doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn float(value: f64) -> FigureValue {
        FigureValue {
            value,
            integer: false,
        }
    }

    fn up(path: &[&str], value: FigureValue) -> FigureUpdate {
        FigureUpdate {
            key_path: path.iter().map(|s| s.to_string()).collect(),
            value,
        }
    }

    #[test]
    fn numbers_read_back_to_the_same_bits() {
        for x in [
            80.94136117760418,
            4.0,
            1e-20,
            -0.0,
            1e300,
            0.1 + 0.2,
            -1.0813185005729054,
        ] {
            let s = toml_number(float(x));
            let back: f64 = Value::from_str(&s).unwrap().as_float().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{s}");
        }
        let count = FigureValue {
            value: 4.0,
            integer: true,
        };
        assert_eq!(toml_number(count), "4");
        assert_eq!(toml_number(float(f64::NAN)), "nan");
    }

    #[test]
    fn values_change_and_everything_else_stays() {
        let text = "# head comment\nformat = 1\n\n[multibody.figures]   # the figures\n\
                    generated_energy_j = 80.9    # J, before\n\
                    energy_audit.residual_j = { value = -1.08, abs = 1e-4 }\n\
                    clutch_engagements = { abs = 0 }\n\
                    # a comment between\n\
                    [multibody.figures.mean_generated_power_w]\nrel = 1e-6\n";
        let out = update_case_text(
            Path::new("c.toml"),
            text,
            &[
                up(
                    &["multibody", "figures", "generated_energy_j"],
                    float(81.25),
                ),
                up(
                    &["multibody", "figures", "energy_audit", "residual_j"],
                    float(-1.5),
                ),
                up(
                    &["multibody", "figures", "clutch_engagements"],
                    FigureValue {
                        value: 6.0,
                        integer: true,
                    },
                ),
                up(
                    &["multibody", "figures", "mean_generated_power_w"],
                    float(16.5),
                ),
            ],
        )
        .unwrap();
        let expected = "# head comment\nformat = 1\n\n[multibody.figures]   # the figures\n\
                        generated_energy_j = 81.25    # J, before\n\
                        energy_audit.residual_j = { value = -1.5, abs = 1e-4 }\n\
                        clutch_engagements = { value = 6, abs = 0 }\n\
                        # a comment between\n\
                        [multibody.figures.mean_generated_power_w]\nrel = 1e-6\nvalue = 16.5\n";
        assert_eq!(out, expected);
        let e = update_case_text(
            Path::new("c.toml"),
            text,
            &[up(&["multibody", "figures", "nope"], float(1.0))],
        )
        .unwrap_err();
        assert!(e.message.contains("no item multibody.figures.nope"));
    }
}
