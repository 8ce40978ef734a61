//! The fuzzing smoke run (issue 19): every file of the committed corpora
//! (`fuzz/corpus/TARGET/`, crash regressions `crash-*` among them) through its fuzz-entry
//! function, then a few hundred deterministic mutations of them per target (bit flips,
//! truncation, splicing, numbers replaced by NaN, infinities, huge and negative values).
//! Any panic fails the test, naming the input. The long, coverage-guided runs are
//! `scripts/fuzz`'s (cargo-afl).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

type Entry = fn(&[u8]);

/// Mutated inputs per target.
const MUTANTS: usize = 300;

fn corpus_dir(target: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/corpus")
        .join(target)
}

/// The corpus of a target, sorted by name; it must not be empty.
fn corpus(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = corpus_dir(target);
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let path = e.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&path).unwrap())
        })
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: empty corpus", dir.display());
    files
}

/// The inputs on which `entry` panicked, each with its panic message. Each input is
/// first written to `CARGO_TARGET_TMPDIR/fuzz-last-input-TAG`: after an abort (a failed
/// allocation cannot be caught) that file is the input that caused it.
fn panics(tag: &str, entry: Entry, inputs: &[(String, Vec<u8>)]) -> Vec<String> {
    let last = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-last-input-{tag}"));
    inputs
        .iter()
        .filter_map(|(name, data)| {
            std::fs::write(&last, data).unwrap();
            catch_unwind(AssertUnwindSafe(|| entry(data)))
                .err()
                .map(|p| {
                    let msg = p
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    format!("{name}: {msg}")
                })
        })
        .collect()
}

/// SplitMix64: a fixed seed gives the same mutants on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// What a number in a text file is replaced with.
const NUMBERS: [&str; 14] = [
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e309",
    "-1e308",
    "-1",
    "-0",
    "0",
    "5e-324",
    "18446744073709551616",
    "-9223372036854775809",
    "4294967295",
];

/// What 8 bytes of a binary file are replaced with (f64 and f32 specials, u32/u64 maxima).
fn binary_specials() -> [[u8; 8]; 8] {
    let f32s = |x: f32| {
        let b = x.to_le_bytes();
        [b[0], b[1], b[2], b[3], b[0], b[1], b[2], b[3]]
    };
    [
        f64::NAN.to_le_bytes(),
        f64::INFINITY.to_le_bytes(),
        f64::MAX.to_le_bytes(),
        (-1.0f64).to_le_bytes(),
        f32s(f32::NAN),
        f32s(f32::INFINITY),
        f32s(f32::MAX),
        u64::MAX.to_le_bytes(),
    ]
}

/// Byte ranges of the numeric tokens of a text (digits with sign, point and exponent).
fn numeric_tokens(data: &[u8]) -> Vec<(usize, usize)> {
    let is_num = |c: u8| c.is_ascii_digit() || matches!(c, b'.' | b'-' | b'+' | b'e' | b'E');
    let mut out = Vec::new();
    let mut i = 0;
    while i < data.len() {
        if data[i].is_ascii_digit()
            || (data[i] == b'-' && data.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let start = i;
            while i < data.len() && is_num(data[i]) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

/// One mutant of the corpus.
fn mutate(rng: &mut Rng, seeds: &[(String, Vec<u8>)]) -> (String, Vec<u8>) {
    let (name, seed) = &seeds[rng.below(seeds.len())];
    let mut d = seed.clone();
    let op = rng.below(6);
    let what = match op {
        0 => {
            for _ in 0..1 + rng.below(8) {
                if !d.is_empty() {
                    let i = rng.below(d.len());
                    d[i] ^= 1 << rng.below(8);
                }
            }
            "bit flips"
        }
        1 => {
            d.truncate(rng.below(d.len() + 1));
            "truncated"
        }
        2 => {
            let (_, other) = &seeds[rng.below(seeds.len())];
            let cut_a = rng.below(d.len() + 1);
            let cut_b = rng.below(other.len() + 1);
            d.truncate(cut_a);
            d.extend_from_slice(&other[cut_b..]);
            "spliced"
        }
        3 | 4 => {
            let tokens = numeric_tokens(&d);
            for _ in 0..1 + rng.below(3) {
                if tokens.is_empty() {
                    break;
                }
                let (a, b) = tokens[rng.below(tokens.len())];
                if b <= d.len() {
                    let with = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
                    d.splice(a..b, with.iter().copied());
                    // The later tokens moved: one replacement per mutant is enough.
                    break;
                }
            }
            "number replaced"
        }
        _ => {
            if d.len() >= 8 {
                let specials = binary_specials();
                let i = rng.below(d.len() - 7);
                d[i..i + 8].copy_from_slice(&specials[rng.below(specials.len())]);
            }
            "binary value replaced"
        }
    };
    (format!("{name} ({what})"), d)
}

fn mutants(target: &str, seed: u64) -> Vec<(String, Vec<u8>)> {
    let seeds = corpus(target);
    let mut rng = Rng(seed);
    (0..MUTANTS)
        .map(|k| {
            let (name, d) = mutate(&mut rng, &seeds);
            (format!("mutant {k} of {name}"), d)
        })
        .collect()
}

fn replay(target: &str, entry: Entry) {
    let failed = panics(&format!("corpus-{target}"), entry, &corpus(target));
    assert!(
        failed.is_empty(),
        "{target}: panics on\n{}",
        failed.join("\n")
    );
}

fn mutation_run(target: &str, entry: Entry) {
    let failed = panics(
        &format!("mutants-{target}"),
        entry,
        &mutants(target, 0x1900 + target.len() as u64),
    );
    assert!(
        failed.is_empty(),
        "{target}: panics on\n{}",
        failed.join("\n")
    );
}

macro_rules! target {
    ($replay:ident, $mutate:ident, $name:literal, $entry:path) => {
        #[test]
        fn $replay() {
            replay($name, $entry);
        }
        #[test]
        fn $mutate() {
            mutation_run($name, $entry);
        }
    };
}

target!(
    corpus_scenario,
    mutants_scenario,
    "scenario",
    twin::fuzz_entry::scenario
);
target!(
    corpus_wamit,
    mutants_wamit,
    "wamit",
    twin::fuzz_entry::wamit
);
target!(corpus_mesh, mutants_mesh, "mesh", twin::fuzz_entry::mesh);
target!(corpus_urdf, mutants_urdf, "urdf", twin::fuzz_entry::urdf);
target!(corpus_mcap, mutants_mcap, "mcap", wec::fuzz_entry::mcap);

#[test]
fn a_panicking_entry_is_reported_with_its_input() {
    fn fragile(data: &[u8]) {
        if data.windows(4).any(|w| w == b"boom") {
            panic!("the parser fell over");
        }
    }
    let inputs = vec![
        ("fine".to_string(), b"all good".to_vec()),
        ("bad".to_string(), b"a boom here".to_vec()),
    ];
    assert_eq!(
        panics("self-test", fragile, &inputs),
        vec!["bad: the parser fell over".to_string()]
    );
}

#[test]
fn mutants_are_deterministic_and_differ_from_the_corpus() {
    let a = mutants("scenario", 7);
    let b = mutants("scenario", 7);
    assert_eq!(a, b, "the same seed must give the same mutants");
    let seeds = corpus("scenario");
    let changed = a
        .iter()
        .filter(|(_, d)| !seeds.iter().any(|(_, s)| s == d))
        .count();
    assert!(
        changed > MUTANTS / 2,
        "only {changed} of {MUTANTS} mutants differ from the corpus"
    );
    assert!(a.iter().any(|(n, _)| n.contains("number replaced")));
}

#[test]
fn the_real_files_parse_so_the_mutants_reach_past_the_first_check() {
    // A corpus of files the parsers reject outright would fuzz only the first check.
    let s = corpus("scenario");
    let toml = &s.iter().find(|(n, _)| n == "ch3-case2.toml").unwrap().1;
    twin::scenario::Scenario::from_str(std::str::from_utf8(toml).unwrap(), None, &[]).unwrap();
    let m = corpus("mesh");
    for (name, data) in m.iter().filter(|(n, _)| n.starts_with("cube")) {
        twin::hydro::mesh::HullMesh::from_bytes(std::path::Path::new(name), data).unwrap();
    }
    let w = corpus("wamit");
    let root = &w
        .iter()
        .find(|(n, _)| n == "hemisphere_a1_root.txt")
        .unwrap()
        .1;
    let parts: Vec<&str> = std::str::from_utf8(root).unwrap().split('\0').collect();
    twin::hydro::wamit::parse_numeric(
        std::path::Path::new("r"),
        parts[0],
        parts[1],
        Some(parts[2]),
    )
    .unwrap();
    let u = corpus("urdf");
    let urdf = &u.iter().find(|(n, _)| n == "wec.urdf").unwrap().1;
    twin::mechanism::Mechanism::from_str(
        std::str::from_utf8(urdf).unwrap(),
        std::path::Path::new("u"),
    )
    .unwrap();
    let c = corpus("mcap");
    let run = &c.iter().find(|(n, _)| n == "run.mcap").unwrap().1;
    let rec = wec::record::read_run_bytes(std::path::Path::new("run.mcap"), run).unwrap();
    assert!(rec.samples.len() == 5, "{} samples", rec.samples.len());
}
