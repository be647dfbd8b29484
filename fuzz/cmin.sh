#!/usr/bin/env bash
# Minimises each target's committed corpus (fuzz/corpus/<target>) together with its working
# corpus (target/fuzz/corpus/<target>, grown by fuzz/run.sh): libFuzzer's set-cover merge on
# edges alone keeps the fewest inputs that reach every edge either reached. The named seeds
# that fuzz/seed.sh writes are kept as well; minimised inputs over CMIN_MAX_KB (32) are left out
# so that the committed corpus stays small (the big plan JSONs' paths are the named seed's).
#   fuzz/cmin.sh [target ...]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${FUZZ_OUT:-target/fuzz}
BIN=$OUT/x86_64-unknown-linux-gnu/release
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=(dataset png urdf config_toml plan_files cdr bag)
fi
export TMPDIR=${FUZZ_TMPDIR:-/dev/shm}
for t in "${TARGETS[@]}"; do
  new=$(mktemp -d)
  mkdir -p "$OUT/corpus/$t"
  nice -n 19 "$BIN/$t" -set_cover_merge=1 -use_counters=0 "$new" "fuzz/corpus/$t" "$OUT/corpus/$t" > "$OUT/cmin-$t.log" 2>&1
  # Keep the named seeds (seed.sh's), drop the other old inputs, add the minimised set less
  # the copies of named seeds (libFuzzer names each input by its SHA-1).
  find "fuzz/corpus/$t" -type f -regextype posix-extended -regex '.*/[0-9a-f]{40}' -delete
  named=$(for f in "fuzz/corpus/$t"/*; do sha1sum < "$f" | cut -c1-40; done)
  for f in "$new"/*; do
    [ "$(stat -c %s "$f")" -le $(( ${CMIN_MAX_KB:-32} * 1024 )) ] || continue
    grep -qx "$(basename "$f")" <<< "$named" || cp "$f" "fuzz/corpus/$t/"
  done
  rm -rf "$new"
  echo "$t: $(ls "fuzz/corpus/$t" | wc -l) files, $(du -sk --apparent-size "fuzz/corpus/$t" | cut -f1) KB"
done
