//! Fuzz target `params`: see `penumbra_fuzz::params`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        penumbra_fuzz::params(bytes);
    });
}
