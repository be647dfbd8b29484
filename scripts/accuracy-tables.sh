#!/usr/bin/env bash
# Every accuracy table of the estimators, measured in simulation on seeds the development did
# not use: calibrate on paper-calibration data of one seed, evaluate on paper-evaluation data of
# other seeds (horizontal, vertical, diameters not in the calibration, tilted pipes; depth
# failing every 15th frame), by the point count, the image edges and their fusion, then the
# intrinsics-only model without calibration.
# Usage: scripts/accuracy-tables.sh [OUT_DIR]   (about 10 minutes on 2 cores)
set -euo pipefail
out=${1:-out/accuracy}
rung() { cargo run --release --quiet -p rung-cli -- "$@"; }
mkdir -p "$out"

rung simulate --preset paper-calibration --seed 101 -o "$out/calibration-data"
rung calibrate "$out/calibration-data" -o "$out/calibration.toml" --plots "$out"

simulate() { # name seed [simulate options]
  local name=$1 seed=$2
  shift 2
  rung simulate --preset paper-evaluation --seed "$seed" -o "$out/$name" "$@" >/dev/null
}
estimate() { # name method [estimate options]
  local name=$1 method=$2
  shift 2
  echo
  echo "== $name, $method${*:+ $*}"
  rung estimate "$out/$name" --method "$method" -o "$out/$name-$method.csv" "$@" | tail -n +2
}
simulate horizontal 202
simulate vertical 203 --orientation vertical
simulate unseen-diameters 204 --diameters-mm 22,40
simulate tilt-image-15 205 --tilt-deg 15
simulate tilt-image-30 206 --tilt-deg 30
simulate tilt-toward-15 207 --tilt-toward-deg 15
simulate tilt-toward-30 208 --tilt-toward-deg 30
simulate depth-failing-every-15 209 --depth-failure-every 15

for name in horizontal vertical unseen-diameters tilt-image-15 tilt-image-30 tilt-toward-15 tilt-toward-30; do
  estimate "$name" point --calibration "$out/calibration.toml"
done
for name in horizontal vertical unseen-diameters; do
  estimate "$name" point
done
for name in horizontal vertical; do
  estimate "$name" edge --calibration "$out/calibration.toml"
  estimate "$name" fused --calibration "$out/calibration.toml"
done
estimate depth-failing-every-15 point --calibration "$out/calibration.toml"
estimate depth-failing-every-15 fused --calibration "$out/calibration.toml" --plot-weights "$out/weights-depth-failing"
