#!/usr/bin/env bash
# Every accuracy table of the estimators, measured in simulation on seeds the development did
# not use, for each depth model: calibrate on paper-calibration frames (pipes horizontal and
# vertical, the protocol of `rung calibrate --help`), evaluate on paper-evaluation frames of
# other seeds (horizontal, vertical, diameters not in the calibration, tilted in the image and
# toward the camera, depth failing every 15th frame) by the point count, the image edges and
# their fusion, then the intrinsics-only model without calibration, and last the cross-model
# tables: calibrated on one depth model, measured on the other.
# Usage: scripts/accuracy-tables.sh [OUT_DIR] [parametric|speckle|both]
#   (both: about 40 minutes on 2 cores, most of it rendering the speckle model's frames)
#   RUNG=path/to/rung runs that binary instead of `cargo run --release -p rung-cli`.
set -euo pipefail
out=${1:-out/accuracy}
models=${2:-both}
case $models in
  both) models="parametric speckle" ;;
  parametric | speckle) ;;
  *)
    echo "scripts/accuracy-tables.sh: unknown depth model '$models'; use parametric, speckle or both" >&2
    exit 2
    ;;
esac
rung() {
  if [[ -n ${RUNG:-} ]]; then "$RUNG" "$@"; else cargo run --release --quiet -p rung-cli -- "$@"; fi
}
mkdir -p "$out"

simulate() { # model name preset seed [simulate options]
  local model=$1 name=$2 preset=$3 seed=$4
  shift 4
  rung simulate --depth-model "$model" --preset "$preset" --seed "$seed" -o "$out/$model/$name" "$@" >/dev/null
}
estimate() { # model name method [estimate options]
  local model=$1 name=$2 method=$3
  shift 3
  echo
  echo "== $model: $name, $method${*:+ $*}"
  rung estimate "$out/$model/$name" --method "$method" -o "$out/$model/$name-$method.csv" "$@" | tail -n +2
}

for model in $models; do
  echo
  echo "######## depth model: $model"
  simulate "$model" calibration-horizontal paper-calibration 1501
  simulate "$model" calibration-vertical paper-calibration 1502 --orientation vertical
  rung calibrate "$out/$model/calibration-horizontal" "$out/$model/calibration-vertical" \
    -o "$out/$model/calibration.toml" --plots "$out/$model"
  simulate "$model" horizontal paper-evaluation 1511
  simulate "$model" vertical paper-evaluation 1512 --orientation vertical
  simulate "$model" unseen-diameters paper-evaluation 1513 --diameters-mm 22,40
  simulate "$model" tilt-image-15 paper-evaluation 1514 --tilt-deg 15
  simulate "$model" tilt-image-30 paper-evaluation 1515 --tilt-deg 30
  simulate "$model" tilt-toward-15 paper-evaluation 1516 --tilt-toward-deg 15
  simulate "$model" tilt-toward-30 paper-evaluation 1517 --tilt-toward-deg 30
  simulate "$model" depth-failing-every-15 paper-evaluation 1518 --depth-failure-every 15
  calibration=$out/$model/calibration.toml
  for name in horizontal vertical unseen-diameters tilt-image-15 tilt-image-30 tilt-toward-15 tilt-toward-30; do
    estimate "$model" "$name" point --calibration "$calibration"
  done
  for name in horizontal vertical unseen-diameters; do
    estimate "$model" "$name" edge --calibration "$calibration"
    estimate "$model" "$name" fused --calibration "$calibration"
  done
  for name in horizontal vertical unseen-diameters; do
    estimate "$model" "$name" point
  done
  estimate "$model" depth-failing-every-15 point --calibration "$calibration"
  estimate "$model" depth-failing-every-15 fused --calibration "$calibration" \
    --plot-weights "$out/$model/weights-depth-failing"
done

if [[ $models == "parametric speckle" ]]; then
  echo
  echo "######## cross-model: calibrated on one depth model, measured on the other"
  for pair in "parametric speckle" "speckle parametric"; do
    read -r from to <<<"$pair"
    for name in horizontal vertical; do
      echo
      echo "== calibrated on $from, measured on $to: $name, point"
      rung estimate "$out/$to/$name" --method point --calibration "$out/$from/calibration.toml" \
        -o "$out/$to/$name-point-calibrated-on-$from.csv" | tail -n +2
    done
  done
fi
