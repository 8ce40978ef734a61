//! The recordings' JSON written straight into a message buffer, byte for byte as
//! serde_json writes the same values (its own formatter does the numbers), without the
//! intermediate structs and `Vec`s: the messages written per sample (`/wec/signals`,
//! `/tf`, `/scene/water`) go through here; the tests of `writer` and `scene` hold the
//! bytes to serde_json's.

use serde_json::ser::{CompactFormatter, Formatter};

use super::scene::{Quat, Stamp, V3};

/// An f64 as serde_json writes it: shortest round-trip digits, `null` for a NaN or an
/// infinity.
pub(crate) fn f64(out: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        // Writing into a Vec cannot fail.
        let _ = CompactFormatter.write_f64(out, v);
    } else {
        out.extend_from_slice(b"null");
    }
}

/// An integer.
pub(crate) fn i64(out: &mut Vec<u8>, v: i64) {
    let _ = CompactFormatter.write_i64(out, v);
}

/// An unsigned integer.
pub(crate) fn u64(out: &mut Vec<u8>, v: u64) {
    let _ = CompactFormatter.write_u64(out, v);
}

/// A string, escaped as serde_json escapes it.
pub(crate) fn string(out: &mut Vec<u8>, s: &str) -> serde_json::Result<()> {
    if s.bytes().all(|b| b >= 0x20 && b != b'"' && b != b'\\') {
        out.reserve(s.len() + 2);
        out.push(b'"');
        out.extend_from_slice(s.as_bytes());
        out.push(b'"');
        Ok(())
    } else {
        serde_json::to_writer(out, s)
    }
}

/// `{"sec":…,"nsec":…}`.
pub(crate) fn stamp(out: &mut Vec<u8>, t: Stamp) {
    out.extend_from_slice(b"{\"sec\":");
    u64(out, t.sec);
    out.extend_from_slice(b",\"nsec\":");
    u64(out, u64::from(t.nsec));
    out.push(b'}');
}

/// `{"x":…,"y":…,"z":…}`.
pub(crate) fn v3(out: &mut Vec<u8>, v: V3) {
    out.extend_from_slice(b"{\"x\":");
    f64(out, v.x);
    out.extend_from_slice(b",\"y\":");
    f64(out, v.y);
    out.extend_from_slice(b",\"z\":");
    f64(out, v.z);
    out.push(b'}');
}

/// `{"x":…,"y":…,"z":…,"w":…}`.
pub(crate) fn quat(out: &mut Vec<u8>, q: Quat) {
    out.extend_from_slice(b"{\"x\":");
    f64(out, q.x);
    out.extend_from_slice(b",\"y\":");
    f64(out, q.y);
    out.extend_from_slice(b",\"z\":");
    f64(out, q.z);
    out.extend_from_slice(b",\"w\":");
    f64(out, q.w);
    out.push(b'}');
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn values_are_serde_jsons_bytes() {
        for s in ["link", "a\"b", "back\\slash", "tab\t", "é", ""] {
            let mut ours = Vec::new();
            string(&mut ours, s).unwrap();
            assert_eq!(ours, serde_json::to_vec(s).unwrap(), "{s}");
        }
        for v in [
            0.0,
            -0.0,
            1.5,
            -1.5,
            1e-5,
            123456.789,
            1e21,
            f64::NAN,
            f64::INFINITY,
        ] {
            let mut ours = Vec::new();
            f64(&mut ours, v);
            assert_eq!(ours, serde_json::to_vec(&v).unwrap(), "{v}");
        }
        let t = Stamp::from_ns(12_345_678_901);
        let mut ours = Vec::new();
        stamp(&mut ours, t);
        assert_eq!(ours, serde_json::to_vec(&t).unwrap());
    }
}
