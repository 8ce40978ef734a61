//! afl target: `twin::fuzz_entry::mesh`.
fn main() {
    afl::fuzz!(|data: &[u8]| {
        twin::fuzz_entry::mesh(data);
    });
}
