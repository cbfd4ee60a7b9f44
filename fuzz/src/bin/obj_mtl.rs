//! Fuzz target `obj_mtl`: see `penumbra_fuzz::obj_mtl`.
fn main() {
    afl::fuzz_nohook!(|bytes: &[u8]| {
        let _ = penumbra_fuzz::obj_mtl(bytes);
    });
}
