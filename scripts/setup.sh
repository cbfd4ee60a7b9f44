#!/usr/bin/env bash
# Installs what penumbra needs on a Debian machine, once: Mesa's lavapipe Vulkan driver (the
# GPU of machines without one), the Vulkan loader, a C++ compiler (nv-flip builds FLIP's C++),
# and the packages the sourcing script lists in the array `extra_packages` (test.sh adds
# chromium, which the report test opens pages in, and xvfb with the X libraries winit loads,
# for the viewer's window tests). Safe to run again: it installs nothing that
# is already there. Sourced by run.sh and test.sh.
set -euo pipefail

packages=(mesa-vulkan-drivers libvulkan1 g++ ${extra_packages[@]+"${extra_packages[@]}"})
missing=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "penumbra: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if ! command -v cargo >/dev/null 2>&1; then
  [ -x "$HOME/.cargo/bin/cargo" ] && export PATH="$HOME/.cargo/bin:$PATH"
fi
if ! command -v cargo >/dev/null 2>&1; then
  echo "penumbra: cargo not found; install Rust 1.95 or newer with rustup (https://rustup.rs)" >&2
  exit 1
fi

# Mesa complains when XDG_RUNTIME_DIR is unset or not private. penumbra makes a private folder
# of its own when it finds none; this one serves the other programs the scripts start.
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
  export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/penumbra-runtime-$(id -u)"
  mkdir -p -m 700 "$XDG_RUNTIME_DIR"
fi
