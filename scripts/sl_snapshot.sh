#!/usr/bin/env bash
# Renders S_l (the `visibility` AOV) and the radiance of every technique × built-in scene at
# 192², plus the variants a refactoring is most likely to disturb, into DIR as EXR files, with
# the `penumbra` binary given (default: target/release/penumbra). Run it on two commits and
# compare the folders with `scripts/sl_diff.sh A B`: a change that claims to keep every image
# is checked this way.
#
#   scripts/sl_snapshot.sh DIR [PENUMBRA]
set -euo pipefail
out=${1:?usage: sl_snapshot.sh DIR [PENUMBRA]}
bin=${2:-target/release/penumbra}
mkdir -p "$out"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}

scenes=(plane-sphere columns spot-room area-light cornell mesh-on-plane mesh-on-plane-loop3)
# technique, then its --set words (space separated, may be empty)
variants=(
  "reference"
  "none"
  "planar_projection"
  "projective_texture"
  "projective_texture filter=nearest blur=2"
  "shadow_volume"
  "shadow_volume mode=zpass"
  "shadow_volume mode=zfail extract=cpu"
  "shadow_volume far=clamp"
  "shadow_map"
  "shadow_map filter=pcf taps=9"
  "shadow_map filter=poisson"
  "shadow_map filter=hardware"
  "shadow_map filter=pcss"
  "shadow_map filter=vsm size=1024"
  "shadow_map filter=esm size=1024"
  "shadow_map omni=paraboloid filter=pcf taps=9"
  "shadow_map omni=paraboloid filter=pcss"
  "shadow_map warp=lispsm"
  "shadow_map warp=psm filter=vsm size=1024"
  "shadow_map warp=cascades filter=pcf taps=9"
  "shadow_map bias=manual receiver_plane=false slope_bias=2 normal_offset=1.5"
  "multi_point"
  "multi_point base=shadow_volume pattern=halton"
)
for scene in "${scenes[@]}"; do
  for v in "${variants[@]}"; do
    read -r technique words <<<"$v"
    sets=()
    for w in $words; do sets+=(--set "$w"); done
    stem="$scene--$(echo "$v" | tr ' =' '_-')"
    if ! "$bin" render --scene "$scene" --technique "$technique" ${sets[@]+"${sets[@]}"} \
        --width 192 --height 192 --seed 7 --out "$out/$stem.png" \
        --aov "visibility=$out/$stem.visibility.exr" --aov "radiance=$out/$stem.radiance.exr" \
        2>"$out/$stem.log"; then
      echo "failed: $stem (see $out/$stem.log)" >&2
    fi
  done
  echo "$scene done" >&2
done
