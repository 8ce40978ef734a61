//! Fuzz entry point of the command line's own parser, the MCAP recording reader (what
//! `wec plot`, `wec render` and playback read a `run.mcap` with). Like
//! [`twin::fuzz_entry`], it must return normally whatever the bytes; the afl binary of
//! `fuzz/` and the corpus replay test (`tests/fuzz_corpus.rs`) call it.

use std::path::Path;

use crate::playback::sample_at;
use crate::record::{inspect_bytes, read_run_bytes, SIGNALS_TOPIC};

/// The MCAP reader: the bytes as a `run.mcap`, inspected and read back as a run, then
/// played back at a few instants. A recording that reads must agree with its inspection
/// (as many samples as `/wec/signals` messages).
pub fn mcap(data: &[u8]) {
    let path = Path::new("fuzz.mcap");
    let inspection = inspect_bytes(path, data);
    let Ok(rec) = read_run_bytes(path, data) else {
        return;
    };
    let inspection = match inspection {
        Ok(i) => i,
        Err(e) => panic!("read as a run but does not inspect: {e}"),
    };
    let signals: u64 = inspection
        .topics
        .iter()
        .filter(|t| t.topic == SIGNALS_TOPIC)
        .map(|t| t.messages)
        .sum();
    assert_eq!(
        signals,
        rec.samples.len() as u64,
        "the inspection counts {signals} signal messages, the reader returned {} samples",
        rec.samples.len()
    );
    let _ = (rec.complete(), rec.model(), inspection.time_range_ns());
    if let (Some(first), Some(last)) = (rec.samples.first(), rec.samples.last()) {
        for t_s in [
            first.time_s,
            0.5 * (first.time_s + last.time_s),
            last.time_s,
        ] {
            let _ = sample_at(&rec.samples, t_s);
        }
    }
    if let Some(text) = rec.scenario_text() {
        let _ = twin::scenario::Scenario::from_str(text, None, &[]);
    }
}
