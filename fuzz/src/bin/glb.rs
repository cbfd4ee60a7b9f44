//! Fuzz target `glb`: see `penumbra_fuzz::glb`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        let _ = penumbra_fuzz::glb(bytes);
    });
}
