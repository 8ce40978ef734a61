//! f64 to text as `format!("{v}")` writes it (the shortest decimal that reads back to the
//! same bits, in positional notation: `0.0001`, `12.5`, `1e21` as `1000000000000000000000`,
//! `-0`, `NaN`, `inf`), at a fraction of its cost: the digits come from Żmij
//! (`zmij`, already serde_json's formatter), and only the layout is done here. The
//! output files (timeseries.csv, mechanism.csv) are written with it, one value at a
//! time, so a run's outputs keep their bytes.
//!
//! Both algorithms give the shortest digit string in the value's rounding interval, the
//! one closest to the value; `tests` check the equality on the special values, every
//! decade's edges and millions of random bit patterns.

/// Appends `v` to `out` exactly as `write!(out, "{v}")` would.
pub fn push_f64(out: &mut Vec<u8>, v: f64) {
    if !v.is_finite() {
        out.extend_from_slice(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    if v == 0.0 {
        out.extend_from_slice(if v.is_sign_negative() { b"-0" } else { b"0" });
        return;
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(v).as_bytes();
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let tail = &text[text.len().saturating_sub(6)..];
    if !tail.contains(&b'e') {
        // Positional already ("12.5", "0.000123", "100.0"): std's text but for the ".0"
        // of an integer.
        let (int, frac) = match text.iter().position(|&c| c == b'.') {
            Some(p) => (&text[..p], &text[p + 1..]),
            None => (text, &text[text.len()..]),
        };
        let frac = if frac == b"0" { &frac[1..] } else { frac };
        let s = if frac.is_empty() {
            -(int.iter().rev().take_while(|&&c| c == b'0').count() as i32)
        } else {
            frac.len() as i32
        };
        if may_be_a_tie(v, s) {
            push_std(out, v);
            return;
        }
        out.reserve(text.len() + 1);
        if negative {
            out.push(b'-');
        }
        out.extend_from_slice(int);
        if !frac.is_empty() {
            out.push(b'.');
            out.extend_from_slice(frac);
        }
        return;
    }
    // Mantissa and exponent: "d.ddd" or "ddd" or "0.000ddd", then "e±xx".
    let (mantissa, exp10) = match text.iter().position(|&c| c == b'e') {
        Some(i) => (&text[..i], parse_exponent(&text[i + 1..])),
        None => (text, 0),
    };
    // All the mantissa's digits without the point: the value is 0.a₁a₂…aₘ × 10^(k + x),
    // k the digits before the point and x the exponent. Leading zeros then each take one
    // from the exponent; trailing zeros go.
    let mut digits = [0u8; 40];
    let mut n = 0usize;
    let mut before_point = 0i32;
    let mut seen_point = false;
    let mut leading_zeros = 0i32;
    for &c in mantissa {
        if c == b'.' {
            seen_point = true;
            continue;
        }
        if !seen_point {
            before_point += 1;
        }
        if n == 0 && c == b'0' {
            leading_zeros += 1;
        } else if n < digits.len() {
            digits[n] = c;
            n += 1;
        }
    }
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    let e = before_point - leading_zeros + exp10;
    if may_be_a_tie(v, n as i32 - e) {
        push_std(out, v);
        return;
    }
    let digits = &digits[..n];
    if negative {
        out.push(b'-');
    }
    if e <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-e) as usize));
        out.extend_from_slice(digits);
    } else if (e as usize) < n {
        let (int, frac) = digits.split_at(e as usize);
        out.extend_from_slice(int);
        out.push(b'.');
        out.extend_from_slice(frac);
    } else {
        out.extend_from_slice(digits);
        out.extend(std::iter::repeat_n(b'0', e as usize - n));
    }
}

/// std's own text, where v lies exactly halfway between two candidates of the shortest
/// length: the two algorithms may break that tie differently (std rounds half up, Żmij
/// to even).
fn push_std(out: &mut Vec<u8>, v: f64) {
    use std::io::Write;
    // Writing into a Vec cannot fail.
    let _ = write!(out, "{v}");
}

/// Whether v can be the midpoint of two decimals of `s` digits after the point (s < 0:
/// units of 10^−s): 2·v·10^s an odd integer. With v = m·2^q, m odd, that needs
/// q + s + 1 = 0 (the factor 5^s only adds odd factors, or must divide m for s < 0); when
/// q + s + 1 > 0, v·10^s is an integer and the digits are exact, when < 0, 2·v·10^s is
/// not an integer.
fn may_be_a_tie(v: f64, s: i32) -> bool {
    let bits = v.to_bits();
    let exp_field = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (m, q) = if exp_field == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), exp_field - 1075)
    };
    let q_odd = q + m.trailing_zeros() as i32;
    q_odd + s + 1 == 0
}

fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, text),
    };
    sign * digits
        .iter()
        .fold(0i32, |acc, &c| acc * 10 + i32::from(c - b'0'))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ours(v: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut out, v);
        String::from_utf8(out).unwrap_or_default()
    }

    fn check(v: f64) {
        assert_eq!(ours(v), format!("{v}"), "bits {:#018x}", v.to_bits());
    }

    #[test]
    fn special_values_and_decade_edges_read_as_std_writes_them() {
        for v in [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            5e-324,
            -5e-324,
            1.0,
            -1.0,
            0.1,
            0.3,
            1.5,
            100.0,
            123456789.0,
            1e21,
            1e22,
            1e-7,
            0.000123,
            2.5e-5,
            9007199254740993.0,
            // Ties between two 17-digit candidates, which std rounds up and Żmij to even.
            f64::from_bits(0x431e_3be3_3fa2_cd99),
            f64::from_bits(0x431e_3be3_3fa2_cd9b),
            0.5,
            12.5,
            -2.25,
        ] {
            check(v);
        }
        for k in -324..=308 {
            let p = 10f64.powi(k);
            for v in [
                p,
                -p,
                p * 1.5,
                p * 9.999_999_999,
                f64::from_bits(p.to_bits() + 1),
            ] {
                check(v);
                check(f64::from_bits(v.to_bits().wrapping_sub(1)));
            }
        }
    }

    /// Random bit patterns over the whole range, and random values of a run's scale.
    #[test]
    fn random_values_read_as_std_writes_them() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            // xorshift64*
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            x.wrapping_mul(0x2545_f491_4f6c_dd1d)
        };
        for _ in 0..2_000_000 {
            check(f64::from_bits(next()));
            let scale = (next() % 20) as i32 - 12;
            let unit = (next() >> 11) as f64 / (1u64 << 53) as f64;
            check((unit - 0.5) * 10f64.powi(scale));
        }
    }
}
