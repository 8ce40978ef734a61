//! Scenario keys: the keys each table allows (taken from the raw structures), suggestions
//! for unknown keys, and the line of every key written in a file.

use std::collections::BTreeMap;

use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;

use super::raw::{
    RawBrake, RawBuoy, RawControl, RawFrame, RawFriction, RawHydro, RawInertiaControl, RawLosses,
    RawPto, RawScenario, RawSensors, RawSimulation, RawStiffnessControl, RawWater, RawWave,
};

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
        "pto.losses" => fields_of::<RawLosses>(),
        "frame" => fields_of::<RawFrame>(),
        "control" => fields_of::<RawControl>(),
        "sensors" => fields_of::<RawSensors>(),
        "control.inertia" => fields_of::<RawInertiaControl>(),
        "control.stiffness" => fields_of::<RawStiffnessControl>(),
        "control.inertia.chamber" => fields_of::<super::HfwChamberParams>(),
        "control.inertia.eha" => fields_of::<super::EhaParams>(),
        "control.stiffness.unit" => fields_of::<super::CsmParams>(),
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

/// The message for an unknown key in `table` (`""` for the top level): the keys allowed
/// there and, when one is close, a suggestion (missing unit, wrong unit, typo).
pub(super) fn unknown_key_message(table: &str, unknown: &str) -> String {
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
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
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
pub(crate) fn line_of_offset(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// Line of every key written in the text, by dotted key.
pub(super) fn key_lines(text: &str) -> BTreeMap<String, usize> {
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
                "urdf",
                "tilt_servo"
            ]
        );
        assert!(allowed_keys("wave").contains(&"frequency_rad_s"));
        assert!(allowed_keys("pto").contains(&"brake"));
        assert_eq!(allowed_keys("").len(), 10);
        assert!(allowed_keys("").contains(&"changes"));
        assert!(allowed_keys("").contains(&"sensors"));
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
