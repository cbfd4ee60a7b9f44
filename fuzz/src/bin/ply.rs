//! Fuzz target `ply`: see `penumbra_fuzz::ply`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        let _ = penumbra_fuzz::ply(bytes);
    });
}
