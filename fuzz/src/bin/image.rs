//! Fuzz target `image`: see `penumbra_fuzz::image`.
fn main() {
    afl::fuzz!(|bytes: &[u8]| {
        let _ = penumbra_fuzz::image(bytes);
    });
}
