#!/usr/bin/env bash
# The accuracy tables of issue 2, measured in simulation: calibrate on paper-calibration data of
# one seed, evaluate on paper-evaluation data of other seeds (horizontal, vertical, diameters not
# in the calibration, tilted pipes), then the intrinsics-only model without calibration.
# Usage: scripts/accuracy-tables.sh [OUT_DIR]   (about 5 minutes on 2 cores)
set -euo pipefail
out=${1:-out/accuracy}
rung() { cargo run --release --quiet -p rung-cli -- "$@"; }
mkdir -p "$out"

rung simulate --preset paper-calibration --seed 101 -o "$out/calibration-data"
rung calibrate "$out/calibration-data" -o "$out/calibration.toml" --plots "$out"

evaluate() { # name seed [simulate options]
  local name=$1 seed=$2
  shift 2
  rung simulate --preset paper-evaluation --seed "$seed" -o "$out/$name" "$@" >/dev/null
  echo
  echo "== $name (seed $seed${*:+, $*}), calibrated"
  rung estimate "$out/$name" --calibration "$out/calibration.toml" -o "$out/$name-results.csv"
}
evaluate horizontal 202
evaluate vertical 203 --orientation vertical
evaluate unseen-diameters 204 --diameters-mm 22,40
evaluate tilt-image-15 205 --tilt-deg 15
evaluate tilt-image-30 206 --tilt-deg 30
evaluate tilt-toward-15 207 --tilt-toward-deg 15
evaluate tilt-toward-30 208 --tilt-toward-deg 30
for name in horizontal vertical unseen-diameters; do
  echo
  echo "== $name, intrinsics-only (no calibration)"
  rung estimate "$out/$name"
done
