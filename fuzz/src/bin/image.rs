//! Fuzz target `image`: see `penumbra_fuzz::image`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        let _ = penumbra_fuzz::image(bytes);
    });
}
