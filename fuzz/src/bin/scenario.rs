//! afl target: `twin::fuzz_entry::scenario`.
fn main() {
    afl::fuzz!(|data: &[u8]| {
        twin::fuzz_entry::scenario(data);
    });
}
