//! Readers for WAMIT's numeric output files (`.1` added mass and damping, `.3` excitation,
//! `.hst` hydrostatics) and for its `.out` report.
//!
//! WAMIT writes every coefficient non-dimensionally with the length scale ULEN (`L`), the
//! water density ρ and gravity g (WAMIT User Manual, §4.1):
//!
//! | quantity | stored | dimensional |
//! |---|---|---|
//! | added mass A_ij | Ā = A/(ρ L^k) | A = Ā ρ L^k |
//! | damping B_ij | B̄ = B/(ρ L^k ω) | B = B̄ ρ L^k ω |
//! | excitation X_i (per unit wave amplitude) | X̄ = X/(ρ g L^m) | X = X̄ ρ g L^m |
//! | hydrostatics C_ij | C̄ = C/(ρ g L^n) | C = C̄ ρ g L^n |
//!
//! with k = 3, 4, 5 for zero, one, two rotational indices, m = 2 for forces and 3 for
//! moments, n = 2 + the number of rotational indices. Periods are in seconds; in the
//! numeric files the period 0 means infinite frequency and −1 zero frequency. Excitation
//! follows WAMIT's time convention: force = Re(X·A·e^{iωt}) for the incident wave
//! η = Re(A·e^{iωt}) at the origin, phase in degrees.
//!
//! Only the rigid-body modes 1 (surge), 3 (heave) and 5 (pitch) of a single body are kept;
//! surge and heave must be present at every frequency.

use std::path::{Path, PathBuf};

use nalgebra::{Complex, Matrix3, Vector3};

use super::dof::Dof;
use super::error::{HydroError, Result};
use super::files::{read_text, read_text_if_present};

/// Non-dimensional WAMIT coefficients as read from the files, before ρ and g are applied.
#[derive(Debug, Clone)]
pub struct WamitData {
    /// Files the data came from (for messages and provenance).
    pub files: Vec<PathBuf>,
    /// Wave frequencies, strictly increasing, finite and positive.
    pub omega_rad_s: Vec<f64>,
    /// Ā at each frequency, DOF order [surge, heave, pitch].
    pub added_mass_bar: Vec<Matrix3<f64>>,
    /// B̄ at each frequency.
    pub damping_bar: Vec<Matrix3<f64>>,
    /// X̄ at each frequency, heading 0°, WAMIT's e^{+iωt} convention.
    pub excitation_bar: Vec<Vector3<Complex<f64>>>,
    /// Ā at infinite frequency, when the file has it.
    pub added_mass_inf_bar: Option<Matrix3<f64>>,
    /// Ā at zero frequency, when the file has it.
    pub added_mass_zero_bar: Option<Matrix3<f64>>,
    /// C̄ hydrostatic restoring matrix.
    pub hydrostatic_bar: Option<Matrix3<f64>>,
    /// ULEN, the length scale of the non-dimensionalisation.
    pub ulen_m: f64,
    /// Gravity, when the file states it (`.out` does; the numeric files do not).
    pub gravity_m_s2: Option<f64>,
    /// Water depth, when the file states it (`f64::INFINITY` for deep water).
    pub depth_m: Option<f64>,
    /// Displaced volume / L³, when the file states it.
    pub volume_bar: Option<f64>,
}

/// Exponent of L in the added-mass and damping scaling.
pub(crate) fn radiation_exponent(i: Dof, j: Dof) -> i32 {
    3 + i32::from(i.is_rotation()) + i32::from(j.is_rotation())
}

/// Exponent of L in the excitation scaling.
pub(crate) fn excitation_exponent(i: Dof) -> i32 {
    2 + i32::from(i.is_rotation())
}

/// Exponent of L in the hydrostatic scaling.
pub(crate) fn hydrostatic_exponent(i: Dof, j: Dof) -> i32 {
    2 + i32::from(i.is_rotation()) + i32::from(j.is_rotation())
}

/// What a period value in a numeric file stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Period {
    Zero,
    Infinite,
    Seconds(f64),
}

fn classify_period(per: f64, path: &Path, line: usize, raw: &str) -> Result<Period> {
    if per == 0.0 {
        Ok(Period::Infinite)
    } else if per == -1.0 {
        Ok(Period::Zero)
    } else if per > 0.0 {
        Ok(Period::Seconds(per))
    } else {
        Err(HydroError::parse(
            path,
            line,
            "a period in seconds (> 0), 0 (infinite frequency) or -1 (zero frequency)",
            raw,
        ))
    }
}

/// Parses one number of a line, rejecting NaN and infinities.
fn number(tok: Option<&str>, path: &Path, line: usize, what: &str, raw: &str) -> Result<f64> {
    let Some(tok) = tok else {
        return Err(HydroError::parse(
            path,
            line,
            format!("{what} (the line ends early)"),
            raw.trim(),
        ));
    };
    // Fortran may write 1.0D+02.
    let cleaned = tok.replace(['D', 'd'], "E");
    match cleaned.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(HydroError::parse(
            path,
            line,
            format!("a finite number for {what}"),
            tok,
        )),
        Err(_) => Err(HydroError::parse(
            path,
            line,
            format!("a number for {what}"),
            tok,
        )),
    }
}

fn index(tok: Option<&str>, path: &Path, line: usize, what: &str, raw: &str) -> Result<usize> {
    let v = number(tok, path, line, what, raw)?;
    if v.fract() != 0.0 || !(1.0..=6.0).contains(&v) {
        return Err(HydroError::parse(
            path,
            line,
            format!("{what} as a mode index 1..6 (a single body)"),
            raw.trim(),
        ));
    }
    Ok(v as usize)
}

/// One frequency's worth of radiation data, in file order.
#[derive(Default, Clone)]
struct RadBlock {
    a: Matrix3<f64>,
    b: Matrix3<f64>,
    seen: [[bool; 3]; 3],
    first_line: usize,
}

impl RadBlock {
    fn set(&mut self, i: Dof, j: Dof, a: f64, b: f64) {
        self.a[(i as usize, j as usize)] = a;
        self.b[(i as usize, j as usize)] = b;
        self.seen[i as usize][j as usize] = true;
    }
    fn has(&self, i: Dof, j: Dof) -> bool {
        self.seen[i as usize][j as usize]
    }
}

#[derive(Default, Clone)]
struct ExcBlock {
    x: Vector3<Complex<f64>>,
    seen: [bool; 3],
    first_line: usize,
}

/// Orders finite-frequency blocks by frequency; they must be strictly monotone in the file
/// (either direction) with no repeats.
fn check_monotone(path: &Path, periods: &[(f64, usize)]) -> Result<bool> {
    if periods.len() < 2 {
        return Ok(true);
    }
    let increasing = periods[1].0 > periods[0].0;
    for w in periods.windows(2) {
        let ok = if increasing {
            w[1].0 > w[0].0
        } else {
            w[1].0 < w[0].0
        };
        if !ok {
            return Err(HydroError::parse(
                path,
                w[1].1,
                format!(
                    "periods in strictly {} order (the previous block had {} s)",
                    if increasing {
                        "increasing"
                    } else {
                        "decreasing"
                    },
                    w[0].0
                ),
                format!("{} s", w[1].0),
            ));
        }
    }
    Ok(increasing)
}

fn require_surge_heave_rad(path: &Path, per: f64, blk: &RadBlock) -> Result<()> {
    for d in [Dof::Surge, Dof::Heave] {
        if !blk.has(d, d) {
            return Err(HydroError::invalid(
                path,
                format!(
                    "the block starting at line {} (period {per} s) has no ({i},{i}) added mass: \
                     surge (1) and heave (3) are required at every frequency",
                    blk.first_line,
                    i = d.wamit_index()
                ),
            ));
        }
    }
    Ok(())
}

/// Radiation blocks of a `.1` file: finite frequencies (period, block), ω = ∞, ω = 0.
type Dot1 = (Vec<(f64, RadBlock)>, Option<RadBlock>, Option<RadBlock>);

/// One finite-frequency row of coefficients: ω, Ā, B̄, X̄.
type Row = (f64, Matrix3<f64>, Matrix3<f64>, Vector3<Complex<f64>>);

/// Reads a WAMIT `.1` file: lines `PER I J Ā [B̄]`.
fn read_dot1(path: &Path) -> Result<Dot1> {
    parse_dot1(path, &read_text(path)?)
}

/// Parses the text of a `.1` file; `path` names it in messages.
fn parse_dot1(path: &Path, text: &str) -> Result<Dot1> {
    let mut finite: Vec<(f64, RadBlock)> = Vec::new();
    let mut inf: Option<RadBlock> = None;
    let mut zero: Option<RadBlock> = None;
    let mut current: Option<Period> = None;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let mut it = raw.split_whitespace();
        let per_raw = number(it.next(), path, line, "the period PER", raw)?;
        let per = classify_period(per_raw, path, line, raw)?;
        let i = index(it.next(), path, line, "the mode index I", raw)?;
        let j = index(it.next(), path, line, "the mode index J", raw)?;
        let a = number(it.next(), path, line, "the added mass Ā(I,J)", raw)?;
        let b = match per {
            Period::Seconds(_) => number(it.next(), path, line, "the damping B̄(I,J)", raw)?,
            _ => it
                .next()
                .map(|t| number(Some(t), path, line, "the damping B̄(I,J)", raw))
                .transpose()?
                .unwrap_or(0.0),
        };
        if it.next().is_some() {
            return Err(HydroError::parse(
                path,
                line,
                "5 columns: PER I J A B (4 for PER = 0 or -1)",
                raw.trim(),
            ));
        }
        let new_block = current != Some(per);
        current = Some(per);
        let (Some(di), Some(dj)) = (Dof::from_wamit(i), Dof::from_wamit(j)) else {
            if new_block {
                if let Period::Seconds(p) = per {
                    finite.push((
                        p,
                        RadBlock {
                            first_line: line,
                            ..Default::default()
                        },
                    ));
                }
            }
            continue;
        };
        let blk = match per {
            Period::Seconds(p) => {
                if new_block {
                    finite.push((
                        p,
                        RadBlock {
                            first_line: line,
                            ..Default::default()
                        },
                    ));
                }
                let Some(last) = finite.last_mut() else {
                    continue;
                };
                &mut last.1
            }
            Period::Infinite => inf.get_or_insert_with(|| RadBlock {
                first_line: line,
                ..Default::default()
            }),
            Period::Zero => zero.get_or_insert_with(|| RadBlock {
                first_line: line,
                ..Default::default()
            }),
        };
        blk.set(di, dj, a, b);
    }
    if finite.is_empty() {
        return Err(HydroError::invalid(
            path,
            "no finite-frequency rows (expected lines `PER I J A B` with PER > 0)",
        ));
    }
    let periods: Vec<(f64, usize)> = finite.iter().map(|(p, b)| (*p, b.first_line)).collect();
    check_monotone(path, &periods)?;
    for (p, b) in &finite {
        require_surge_heave_rad(path, *p, b)?;
    }
    Ok((finite, inf, zero))
}

/// Reads a WAMIT `.3` file: lines `PER BETA I Mod Pha Re Im`, keeping heading 0°.
fn read_dot3(path: &Path) -> Result<Vec<(f64, ExcBlock)>> {
    parse_dot3(path, &read_text(path)?)
}

/// Parses the text of a `.3` file; `path` names it in messages.
fn parse_dot3(path: &Path, text: &str) -> Result<Vec<(f64, ExcBlock)>> {
    let mut blocks: Vec<(f64, ExcBlock)> = Vec::new();
    let mut headings_seen: Vec<f64> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let mut it = raw.split_whitespace();
        let per_raw = number(it.next(), path, line, "the period PER", raw)?;
        let per = classify_period(per_raw, path, line, raw)?;
        let beta = number(it.next(), path, line, "the wave heading BETA", raw)?;
        let i = index(it.next(), path, line, "the mode index I", raw)?;
        let _modulus = number(it.next(), path, line, "Mod(X̄)", raw)?;
        let _phase = number(it.next(), path, line, "Pha(X̄)", raw)?;
        let re = number(it.next(), path, line, "Re(X̄)", raw)?;
        let im = number(it.next(), path, line, "Im(X̄)", raw)?;
        if it.next().is_some() {
            return Err(HydroError::parse(
                path,
                line,
                "7 columns: PER BETA I Mod Pha Re Im",
                raw.trim(),
            ));
        }
        if !headings_seen.contains(&beta) {
            headings_seen.push(beta);
        }
        if beta.abs() > 1e-9 {
            continue;
        }
        let Period::Seconds(p) = per else {
            continue;
        };
        if blocks.last().map(|(lp, _)| *lp) != Some(p) {
            blocks.push((
                p,
                ExcBlock {
                    first_line: line,
                    ..Default::default()
                },
            ));
        }
        if let (Some(d), Some(last)) = (Dof::from_wamit(i), blocks.last_mut()) {
            last.1.x[d as usize] = Complex::new(re, im);
            last.1.seen[d as usize] = true;
        }
    }
    if blocks.is_empty() {
        return Err(HydroError::invalid(
            path,
            format!(
                "no excitation rows for wave heading 0° (headings found: {headings_seen:?}); \
                 expected lines `PER BETA I Mod Pha Re Im`"
            ),
        ));
    }
    let periods: Vec<(f64, usize)> = blocks.iter().map(|(p, b)| (*p, b.first_line)).collect();
    check_monotone(path, &periods)?;
    for (p, b) in &blocks {
        for d in [Dof::Surge, Dof::Heave] {
            if !b.seen[d as usize] {
                return Err(HydroError::invalid(
                    path,
                    format!(
                        "the block starting at line {} (period {p} s) has no excitation for mode {}: \
                         surge (1) and heave (3) are required",
                        b.first_line,
                        d.wamit_index()
                    ),
                ));
            }
        }
    }
    Ok(blocks)
}

/// Parses the text of a WAMIT `.hst` file (read from `path`): lines `I J C̄`.
fn parse_hst(path: &Path, text: &str) -> Result<Matrix3<f64>> {
    let mut c = Matrix3::zeros();
    let mut heave_seen = false;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let mut it = raw.split_whitespace();
        let i = index(it.next(), path, line, "the mode index I", raw)?;
        let j = index(it.next(), path, line, "the mode index J", raw)?;
        let v = number(it.next(), path, line, "the stiffness C̄(I,J)", raw)?;
        if it.next().is_some() {
            return Err(HydroError::parse(
                path,
                line,
                "3 columns: I J C",
                raw.trim(),
            ));
        }
        if let (Some(di), Some(dj)) = (Dof::from_wamit(i), Dof::from_wamit(j)) {
            c[(di as usize, dj as usize)] = v;
            heave_seen |= di == Dof::Heave && dj == Dof::Heave;
        }
    }
    if !heave_seen {
        return Err(HydroError::invalid(
            path,
            "no (3,3) heave stiffness row (expected a line `3 3 C33`)",
        ));
    }
    Ok(c)
}

fn omega_of_period(per_s: f64) -> f64 {
    2.0 * std::f64::consts::PI / per_s
}

/// Reads `ROOT.1`, `ROOT.3` and (if present) `ROOT.hst`.
pub fn read_numeric(root: &Path) -> Result<WamitData> {
    let p1 = with_ext(root, "1");
    let p3 = with_ext(root, "3");
    let phst = with_ext(root, "hst");
    let dot1 = read_dot1(&p1)?;
    let exc = read_dot3(&p3)?;
    let hst = match read_text_if_present(&phst)? {
        Some(text) => Some(parse_hst(&phst, &text)?),
        None => None,
    };
    let mut files = vec![p1.clone(), p3.clone()];
    if hst.is_some() {
        files.push(phst);
    }
    combine_numeric(&p1, &p3, files, dot1, exc, hst)
}

/// Parses the texts of `ROOT.1`, `ROOT.3` and (if given) `ROOT.hst` as [`read_numeric`]
/// reads them; `root` names the files in messages. No file is read.
pub fn parse_numeric(root: &Path, dot1: &str, dot3: &str, hst: Option<&str>) -> Result<WamitData> {
    let p1 = with_ext(root, "1");
    let p3 = with_ext(root, "3");
    let phst = with_ext(root, "hst");
    let dot1 = parse_dot1(&p1, dot1)?;
    let exc = parse_dot3(&p3, dot3)?;
    let hst = hst.map(|text| parse_hst(&phst, text)).transpose()?;
    let mut files = vec![p1.clone(), p3.clone()];
    if hst.is_some() {
        files.push(phst);
    }
    combine_numeric(&p1, &p3, files, dot1, exc, hst)
}

/// Matches the `.3` excitation (from `p3`) to the `.1` radiation (from `p1`) by period;
/// `files` are `.1`, `.3` and (with `hst`) `.hst`.
fn combine_numeric(
    p1: &Path,
    p3: &Path,
    files: Vec<PathBuf>,
    (rad, inf, zero): Dot1,
    exc: Vec<(f64, ExcBlock)>,
    hst: Option<Matrix3<f64>>,
) -> Result<WamitData> {
    // Match excitation to radiation by period.
    let mut rows: Vec<Row> = Vec::new();
    for (per, blk) in &rad {
        let Some((_, x)) = exc.iter().find(|(pe, _)| ((pe - per) / per).abs() < 1e-6) else {
            return Err(HydroError::invalid(
                p3,
                format!(
                    "no excitation for the period {per} s that {} has at line {}",
                    p1.display(),
                    blk.first_line
                ),
            ));
        };
        rows.push((omega_of_period(*per), blk.a, blk.b, x.x));
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(WamitData {
        files,
        omega_rad_s: rows.iter().map(|r| r.0).collect(),
        added_mass_bar: rows.iter().map(|r| r.1).collect(),
        damping_bar: rows.iter().map(|r| r.2).collect(),
        excitation_bar: rows.iter().map(|r| r.3).collect(),
        added_mass_inf_bar: inf.map(|b| b.a),
        added_mass_zero_bar: zero.map(|b| b.a),
        hydrostatic_bar: hst,
        ulen_m: 1.0,
        gravity_m_s2: None,
        depth_m: None,
        volume_bar: None,
    })
}

/// `root` with the extension `ext` appended (`cap.1` from `cap`), keeping dots in the stem.
pub fn with_ext(root: &Path, ext: &str) -> PathBuf {
    let mut s = root.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Text after the first `:` of a line, split into whitespace tokens.
fn after_colon(raw: &str) -> Vec<&str> {
    raw.split_once(':')
        .map(|(_, r)| r.split_whitespace().collect())
        .unwrap_or_default()
}

#[derive(PartialEq, Clone, Copy)]
enum OutSection {
    None,
    Radiation { with_damping: bool },
    Excitation { diffraction: bool },
}

/// One `Wave period = …` block of a `.out` report.
struct OutBlock {
    period: Period,
    line: usize,
    rad: RadBlock,
    diffraction: ExcBlock,
    haskind: ExcBlock,
}

impl OutBlock {
    /// An empty block starting at `line`.
    fn new(period: Period, line: usize) -> Self {
        Self {
            period,
            line,
            rad: RadBlock {
                first_line: line,
                ..Default::default()
            },
            diffraction: ExcBlock {
                first_line: line,
                ..Default::default()
            },
            haskind: ExcBlock {
                first_line: line,
                ..Default::default()
            },
        }
    }
}

/// Reads a WAMIT `.out` report (versions 6 and 7, low- or higher-order).
pub fn read_out(path: &Path) -> Result<WamitData> {
    parse_out(path, &read_text(path)?)
}

/// Parses the text of a `.out` report as [`read_out`] reads it; `path` names it in
/// messages. No file is read.
pub fn parse_out(path: &Path, text: &str) -> Result<WamitData> {
    if !text.contains("WAMIT") {
        return Err(HydroError::invalid(
            path,
            "not a WAMIT .out report (no 'WAMIT' banner)",
        ));
    }
    let mut report = OutReport::new(path);
    for (n, raw) in text.lines().enumerate() {
        report.line(n + 1, raw)?;
    }
    report.finish()
}

/// What has been read of a `.out` report so far, line by line.
struct OutReport<'a> {
    path: &'a Path,
    ulen: Option<f64>,
    gravity: Option<f64>,
    depth: Option<f64>,
    volume: Option<f64>,
    c: Matrix3<f64>,
    c_seen: bool,
    blocks: Vec<OutBlock>,
    section: OutSection,
    heading_zero: bool,
}

impl<'a> OutReport<'a> {
    fn new(path: &'a Path) -> Self {
        Self {
            path,
            ulen: None,
            gravity: None,
            depth: None,
            volume: None,
            c: Matrix3::zeros(),
            c_seen: false,
            blocks: Vec::new(),
            section: OutSection::None,
            heading_zero: false,
        }
    }

    /// Takes the line numbered `line` (1-based).
    fn line(&mut self, line: usize, raw: &str) -> Result<()> {
        let t = raw.trim();
        if self.header_line(line, raw, t)? {
            return Ok(());
        }
        if t.starts_with("Wave period") {
            let period = self.period(line, raw, t)?;
            self.blocks.push(OutBlock::new(period, line));
            self.section = OutSection::None;
            return Ok(());
        }
        if self.section_line(line, raw, t)? {
            return Ok(());
        }
        let first_is_int = t
            .split_whitespace()
            .next()
            .is_some_and(|s| s.chars().all(|ch| ch.is_ascii_digit()));
        if !first_is_int {
            // A header, a banner or another section (RAOs, drift forces, …) ends the current
            // table; a blank line inside a table is skipped.
            if !t.is_empty() && !t.starts_with("I ") && !t.starts_with("I  ") {
                self.section = OutSection::None;
            }
            return Ok(());
        }
        self.table_row(line, raw, t)
    }

    /// The header's gravity, length scale, depth, volume and hydrostatics lines; whether
    /// `t` was one of them.
    fn header_line(&mut self, line: usize, raw: &str, t: &str) -> Result<bool> {
        let path = self.path;
        if t.starts_with("Gravity:") {
            let toks: Vec<&str> = t.split_whitespace().collect();
            self.gravity = Some(number(
                toks.get(1).copied(),
                path,
                line,
                "the gravity",
                raw,
            )?);
            if let Some(pos) = toks.iter().position(|s| *s == "scale:") {
                self.ulen = Some(number(
                    toks.get(pos + 1).copied(),
                    path,
                    line,
                    "the length scale",
                    raw,
                )?);
            }
            return Ok(true);
        }
        if t.starts_with("Water depth:") {
            let toks = after_colon(t);
            self.depth = Some(match toks.first() {
                Some(s) if s.eq_ignore_ascii_case("infinite") => f64::INFINITY,
                other => number(other.copied(), path, line, "the water depth", raw)?,
            });
            return Ok(true);
        }
        if t.starts_with("Volumes (VOLX,VOLY,VOLZ):") {
            let toks = after_colon(t);
            self.volume = Some(number(toks.get(2).copied(), path, line, "VOLZ", raw)?);
            return Ok(true);
        }
        for (prefix, row) in [
            ("C(3,3),C(3,4),C(3,5):", [(3, 3), (3, 4), (3, 5)]),
            ("C(4,4),C(4,5),C(4,6):", [(4, 4), (4, 5), (4, 6)]),
        ] {
            if t.starts_with(prefix) {
                let toks = after_colon(t);
                for (k, (i, j)) in row.iter().enumerate() {
                    let v = number(toks.get(k).copied(), path, line, prefix, raw)?;
                    if let (Some(di), Some(dj)) = (Dof::from_wamit(*i), Dof::from_wamit(*j)) {
                        self.c[(di as usize, dj as usize)] = v;
                        self.c[(dj as usize, di as usize)] = v;
                    }
                }
                self.c_seen |= row == [(3, 3), (3, 4), (3, 5)];
                // Like any other line that is not a table row, it ends the current table.
                self.section = OutSection::None;
                return Ok(true);
            }
        }
        if t.starts_with("C(5,5),C(5,6):") {
            let toks = after_colon(t);
            self.c[(2, 2)] = number(toks.first().copied(), path, line, "C(5,5)", raw)?;
            return Ok(true);
        }
        Ok(false)
    }

    /// The period of a `Wave period …` line.
    fn period(&self, line: usize, raw: &str, t: &str) -> Result<Period> {
        let path = self.path;
        if t.starts_with("Wave period = infinite") {
            Ok(Period::Zero)
        } else if t.starts_with("Wave period = zero") {
            Ok(Period::Infinite)
        } else if let Some(rest) = t.strip_prefix("Wave period (sec) =") {
            let v = number(
                rest.split_whitespace().next(),
                path,
                line,
                "the period",
                raw,
            )?;
            if v <= 0.0 {
                return Err(HydroError::parse(
                    path,
                    line,
                    "a positive period",
                    raw.trim(),
                ));
            }
            Ok(Period::Seconds(v))
        } else {
            Err(HydroError::parse(
                path,
                line,
                "'Wave period (sec) = …', 'Wave period = infinite' or 'Wave period = zero'",
                raw.trim(),
            ))
        }
    }

    /// The headers that open a table, and the wave heading of an excitation table;
    /// whether `t` was one of them.
    fn section_line(&mut self, line: usize, raw: &str, t: &str) -> Result<bool> {
        if t.starts_with("ADDED-MASS AND DAMPING COEFFICIENTS") {
            self.section = OutSection::Radiation { with_damping: true };
        } else if t.starts_with("ADDED-MASS COEFFICIENTS") {
            self.section = OutSection::Radiation {
                with_damping: false,
            };
        } else if t.starts_with("DIFFRACTION EXCITING FORCES AND MOMENTS") {
            self.section = OutSection::Excitation { diffraction: true };
            self.heading_zero = false;
        } else if t.starts_with("HASKIND EXCITING FORCES AND MOMENTS") {
            self.section = OutSection::Excitation { diffraction: false };
            self.heading_zero = false;
        } else if t.starts_with("Wave Heading (deg) :") {
            let v = number(
                t.split(':')
                    .nth(1)
                    .and_then(|s| s.split_whitespace().next()),
                self.path,
                line,
                "the wave heading",
                raw,
            )?;
            self.heading_zero = v.abs() < 1e-9;
        } else {
            return Ok(false);
        }
        Ok(true)
    }

    /// A row of the current table (one starting with an integer).
    fn table_row(&mut self, line: usize, raw: &str, t: &str) -> Result<()> {
        let path = self.path;
        let Some(blk) = self.blocks.last_mut() else {
            return Ok(());
        };
        match self.section {
            OutSection::None => Ok(()),
            OutSection::Radiation { with_damping } => {
                let mut it = t.split_whitespace();
                let i = index(it.next(), path, line, "the mode index I", raw)?;
                let j = index(it.next(), path, line, "the mode index J", raw)?;
                let a = number(it.next(), path, line, "A(I,J)", raw)?;
                let b = if with_damping {
                    number(it.next(), path, line, "B(I,J)", raw)?
                } else {
                    0.0
                };
                if let (Some(di), Some(dj)) = (Dof::from_wamit(i), Dof::from_wamit(j)) {
                    blk.rad.set(di, dj, a, b);
                }
                Ok(())
            }
            OutSection::Excitation { diffraction } => {
                if !self.heading_zero {
                    return Ok(());
                }
                let mut it = t.split_whitespace();
                let i = index(it.next(), path, line, "the mode index I", raw)?;
                let modulus = number(it.next(), path, line, "Mod[X(I)]", raw)?;
                let phase_deg = number(it.next(), path, line, "Pha[X(I)]", raw)?;
                let x = Complex::from_polar(modulus, phase_deg.to_radians());
                let target = if diffraction {
                    &mut blk.diffraction
                } else {
                    &mut blk.haskind
                };
                if let Some(d) = Dof::from_wamit(i) {
                    target.x[d as usize] = x;
                    target.seen[d as usize] = true;
                }
                Ok(())
            }
        }
    }

    /// Checks what was read and orders it by frequency.
    fn finish(self) -> Result<WamitData> {
        let path = self.path;
        let (Some(ulen_m), Some(_)) = (self.ulen, self.gravity) else {
            return Err(HydroError::invalid(
                path,
                "unexpected layout: no 'Gravity: … Length scale: …' line in the header",
            ));
        };
        if ulen_m <= 0.0 {
            return Err(HydroError::invalid(
                path,
                format!("the length scale ULEN must be positive, found {ulen_m}"),
            ));
        }
        let mut inf = None;
        let mut zero = None;
        let mut finite: Vec<&OutBlock> = Vec::new();
        for b in &self.blocks {
            match b.period {
                Period::Infinite => inf = Some(b.rad.a),
                Period::Zero => zero = Some(b.rad.a),
                Period::Seconds(_) => finite.push(b),
            }
        }
        let mut rows = out_rows(path, &finite)?;
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(WamitData {
            files: vec![path.to_path_buf()],
            omega_rad_s: rows.iter().map(|r| r.0).collect(),
            added_mass_bar: rows.iter().map(|r| r.1).collect(),
            damping_bar: rows.iter().map(|r| r.2).collect(),
            excitation_bar: rows.iter().map(|r| r.3).collect(),
            added_mass_inf_bar: inf,
            added_mass_zero_bar: zero,
            hydrostatic_bar: self.c_seen.then_some(self.c),
            ulen_m,
            gravity_m_s2: self.gravity,
            depth_m: self.depth,
            volume_bar: self.volume,
        })
    }
}

/// The rows of the finite-frequency blocks of a `.out` report, in file order, after
/// checking that the periods are monotone and surge and heave are present in each block.
/// The diffraction excitation is taken when the block has it, Haskind's otherwise.
fn out_rows(path: &Path, finite: &[&OutBlock]) -> Result<Vec<Row>> {
    if finite.is_empty() {
        return Err(HydroError::invalid(
            path,
            "unexpected layout: no 'Wave period (sec) = …' blocks with added mass and damping",
        ));
    }
    let periods: Vec<(f64, usize)> = finite
        .iter()
        .map(|b| match b.period {
            Period::Seconds(p) => (p, b.line),
            _ => (0.0, b.line),
        })
        .collect();
    check_monotone(path, &periods)?;
    let mut rows = Vec::new();
    for (b, (per, _)) in finite.iter().zip(&periods) {
        require_surge_heave_rad(path, *per, &b.rad)?;
        let exc = if b.diffraction.seen[0] || b.diffraction.seen[1] {
            &b.diffraction
        } else {
            &b.haskind
        };
        for d in [Dof::Surge, Dof::Heave] {
            if !exc.seen[d as usize] {
                return Err(HydroError::invalid(
                    path,
                    format!(
                        "the block at line {} (period {per} s) has no exciting force for mode {} at heading 0°",
                        b.line,
                        d.wamit_index()
                    ),
                ));
            }
        }
        rows.push((omega_of_period(*per), b.rad.a, b.rad.b, exc.x));
    }
    Ok(rows)
}
