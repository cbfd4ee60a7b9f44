//! Fuzz target `gltf_json`: see `penumbra_fuzz::gltf_json`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        let _ = penumbra_fuzz::gltf_json(bytes);
    });
}
