//! Fuzz target `light_look`: see `penumbra_fuzz::light_look`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        let _ = penumbra_fuzz::light_look(bytes);
    });
}
