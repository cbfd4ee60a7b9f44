#!/usr/bin/env bash
# Coverage-guided fuzzing of penumbra's inputs (issue 26): every target under fuzz/src/bin/ runs
# SECONDS (default 600) under AFL++, from the committed corpus fuzz/corpus/TARGET, one after the
# other. A crash, an abort (a panic, or more than 2 GiB held at once) or a hang over 10 s fails
# the run and names the input that did it; each target's executions per second and coverage are
# printed, and AFL++'s whole output is kept under fuzz/out/TARGET.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# Replaying one input: fuzz/target/release/TARGET < FILE (the binary reads stdin outside AFL++).
# Needs cargo-afl, which builds AFL++ from its own sources when installed (installed here when
# missing). The targets are built in fuzz/target with AFL++'s instrumentation.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
shift || true
# make: cargo-afl builds AFL++ (its fuzzer and the runtime the targets link) with it.
extra_packages=(make)
source scripts/setup.sh

if ! cargo afl --version >/dev/null 2>&1; then
  echo "penumbra: installing cargo-afl (it builds AFL++)" >&2
  cargo install cargo-afl --version 0.18.2 --locked --quiet
fi
(cd fuzz && cargo afl build --release --locked --quiet)

if [ $# -gt 0 ]; then
  targets=("$@")
else
  targets=()
  for f in fuzz/src/bin/*.rs; do targets+=("$(basename "$f" .rs)"); done
fi

# No UI (a log instead), no CPU-frequency or core-pattern checks (CI machines and containers
# cannot change them: crashes are still seen, as aborts of the target), no CPU binding.
export AFL_NO_UI=1 AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_AFFINITY=1
# One worker thread for rayon: the machine's other core is left to a second fuzzer (or the build).
export RAYON_NUM_THREADS=1
failed=0
printf '%-12s %8s %10s %10s %9s %7s %6s\n' target seconds execs exec/s edges bitmap corpus
for t in "${targets[@]}"; do
  out="fuzz/out/$t"
  rm -rf "$out" "$out.log"
  mkdir -p fuzz/out
  # -V: stop after SECONDS; -t: an input running over 10 s is a hang.
  if ! cargo afl fuzz -V "$seconds" -t 10000 -i "fuzz/corpus/$t" -o "$out" "fuzz/target/release/$t" >"$out.log" 2>&1; then
    echo "penumbra: fuzz target $t did not run; see $out.log" >&2
    tail -20 "$out.log" >&2
    failed=1
    continue
  fi
  stats="$out/default/fuzzer_stats"
  value() { sed -n "s/^$1 *: *//p" "$stats"; }
  printf '%-12s %8s %10s %10s %9s %7s %6s\n' "$t" "$(value run_time)" "$(value execs_done)" "$(value execs_per_sec)" \
    "$(value edges_found)/$(value total_edges)" "$(value bitmap_cvg)" "$(value corpus_count)"
  for kind in crashes hangs; do
    found=$(find "$out/default/$kind" -type f ! -name README.txt 2>/dev/null | head -5)
    if [ -n "$found" ]; then
      echo "penumbra: fuzz target $t found $kind:" >&2
      echo "$found" >&2
      failed=1
    fi
  done
done
exit "$failed"
