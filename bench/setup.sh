# Sourced by the bench scripts after `cd` to the repository root: the output folder
# ($OUT, default out/bench/<name>), a private XDG_RUNTIME_DIR (quiets Mesa), the release build
# and the path of its binary ($penumbra, under $CARGO_TARGET_DIR when set).
# Usage: bench_setup NAME
bench_setup() {
  out=${OUT:-out/bench/$1}
  mkdir -p "$out"
  export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
  cargo build --release --quiet -p penumbra-cli
  penumbra=target/release/penumbra
  if [ -n "${CARGO_TARGET_DIR:-}" ]; then penumbra="$CARGO_TARGET_DIR/release/penumbra"; fi
}
