#!/usr/bin/env bash
# Runs fuzz targets one after another for FUZZ_SECONDS each (libFuzzer in fork mode with one
# job, so a crash is recorded and the campaign goes on) and prints, per target: executions,
# time run, crashes (plus timeouts and out-of-memory inputs) and the corpus size.
#   fuzz/run.sh [target ...]       (default: every target; build first with `make fuzz-build`)
# Each target's corpus: fuzz/corpus/<target> (the seeds, read only) and the working corpus
# target/fuzz/corpus/<target> (new inputs go there); crashing inputs go to
# target/fuzz/artifacts/<target>/. Logs: target/fuzz/logs/<target>.log.
set -uo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${FUZZ_SECONDS:-600}
OUT=${FUZZ_OUT:-target/fuzz}
BIN=$OUT/x86_64-unknown-linux-gnu/release
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=(dataset png urdf config_toml plan_files cdr bag)
fi
# The readers that take a path read from a scratch folder: keep it in memory.
export TMPDIR=${FUZZ_TMPDIR:-/dev/shm}
failed=0
printf '%-12s %12s %8s %8s %9s %8s %10s\n' target executions exec/s time_s crashes corpus corpus_kb
for t in "${TARGETS[@]}"; do
  work=$OUT/corpus/$t art=$OUT/artifacts/$t log=$OUT/logs/$t.log
  mkdir -p "$work" "$art" "$(dirname "$log")"
  before=$(ls "$art" | wc -l)
  start=$(date +%s)
  nice -n 19 "$BIN/$t" "$work" "fuzz/corpus/$t" -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$art/" > "$log" 2>&1
  took=$(( $(date +%s) - start ))
  last=$(grep -E '^#[0-9]+: cov:' "$log" | tail -1)
  execs=$(sed -E 's/^#([0-9]+):.*/\1/' <<< "$last")
  bad=$(sed -nE 's#.*oom/timeout/crash: ([0-9]+)/([0-9]+)/([0-9]+).*#\1 \2 \3#p' <<< "$last")
  read -r ooms timeouts crashes <<< "${bad:-0 0 0}"
  found=$(( $(ls "$art" | wc -l) - before ))
  files=$(ls "$work" | wc -l)
  kb=$(du -sk "$work" | cut -f1)
  printf '%-12s %12s %8s %8s %9s %8s %10s\n' "$t" "${execs:-0}" "$(( ${execs:-0} / (took > 0 ? took : 1) ))" \
    "$took" "$crashes/$timeouts/$ooms" "$files" "$kb"
  if [ "$found" -gt 0 ] || [ "$crashes$timeouts$ooms" != 000 ]; then
    failed=1
    ls "$art" | sed "s#^#  new input: $art/#"
  fi
done
echo "(crashes as crash/timeout/oom; executions and the counts from libFuzzer's last status line)"
exit $failed
