//! afl target: `twin::fuzz_entry::wamit`.
fn main() {
    afl::fuzz!(|data: &[u8]| {
        twin::fuzz_entry::wamit(data);
    });
}
