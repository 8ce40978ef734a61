//! afl target: `twin::fuzz_entry::urdf`.
fn main() {
    afl::fuzz!(|data: &[u8]| {
        twin::fuzz_entry::urdf(data);
    });
}
