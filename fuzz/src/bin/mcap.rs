//! afl target: `wec::fuzz_entry::mcap`.
fn main() {
    afl::fuzz!(|data: &[u8]| {
        wec::fuzz_entry::mcap(data);
    });
}
