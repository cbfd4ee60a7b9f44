//! Fuzz target `setup`: see `penumbra_fuzz::setup`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        penumbra_fuzz::setup(bytes);
    });
}
