#!/bin/sh
# Soak of the assist node: `rung node --mode assist` fed one trial frame at HZ (30) for MINUTES
# (30) by crates/ros-sim/examples/soak_feed.rs (colour, aligned depth, camera_info, odometry at
# rest, a click every 5 s, each plan declined), both inside the private network namespace
# (scripts/netns-run.sh). Every SAMPLE_S (10) seconds it prints the node's resident memory and
# its CPU share over the last interval, and at the end RSS at start (the first sample), end and
# maximum and CPU mean and maximum.
#
#   scripts/soak.sh [MINUTES] [HZ]         (RUNG=path/to/rung, FEED=path/to/soak_feed: given binaries)
#
# Builds the release binary and the feeder first (cargo, nice). Runs at nice 10.
set -eu
MINUTES=${1:-30}
HZ=${2:-30}
SAMPLE_S=${SAMPLE_S:-10}
cd "$(dirname "$0")/.."
TARGET=${CARGO_TARGET_DIR:-target}
if [ -z "${RUNG:-}" ]; then
    nice cargo build --release --quiet -p rung-cli
    RUNG=$TARGET/release/rung
fi
if [ -z "${FEED:-}" ]; then
    nice cargo build --release --quiet -p rung-ros-sim --example soak_feed
    FEED=$TARGET/release/examples/soak_feed
fi
SECONDS_TOTAL=$((MINUTES * 60))
exec scripts/netns-run.sh sh -c '
    set -eu
    rung=$1 feed=$2 total=$3 hz=$4 every=$5
    log=$(mktemp)
    nice -n 10 "$rung" node --mode assist --config-dir config --urdf urdf/rung_robot.urdf 2> "$log" &
    node=$!
    trap "kill $node 2>/dev/null || true; rm -f $log" EXIT
    nice -n 10 "$feed" "$total" "$hz" > "$log.feed" 2>&1 &
    feed_pid=$!
    ticks=$(getconf CLK_TCK)
    cpu() { awk "{print \$14 + \$15}" /proc/$node/stat; }
    rss() { awk "/^VmRSS/ {print \$2}" /proc/$node/status; }
    echo "t_s rss_mb cpu_pct"
    start_rss=$(rss) max_rss=$start_rss now_rss=$start_rss last_cpu=$(cpu) t=0 n=0 sum=0 max_cpu=0
    echo "$t $(echo "$start_rss" | awk "{printf \"%.1f\", \$1 / 1024}") -"
    while kill -0 $feed_pid 2>/dev/null && [ "$t" -lt "$total" ]; do
        sleep "$every"
        t=$((t + every))
        kill -0 $node 2>/dev/null || { echo "the node exited:"; tail -5 "$log"; exit 1; }
        now_cpu=$(cpu) now_rss=$(rss)
        pct=$(awk -v a="$last_cpu" -v b="$now_cpu" -v k="$ticks" -v s="$every" "BEGIN {printf \"%.1f\", 100 * (b - a) / k / s}")
        last_cpu=$now_cpu
        [ "$now_rss" -gt "$max_rss" ] && max_rss=$now_rss
        n=$((n + 1))
        # The start: the first sample, once the node is up (at 0 s it has only just started).
        [ "$n" -eq 1 ] && start_rss=$now_rss
        sum=$(awk -v a="$sum" -v b="$pct" "BEGIN {print a + b}")
        max_cpu=$(awk -v a="$max_cpu" -v b="$pct" "BEGIN {print (b > a) ? b : a}")
        echo "$t $(echo "$now_rss" | awk "{printf \"%.1f\", \$1 / 1024}") $pct"
    done
    wait $feed_pid || true
    cat "$log.feed"; rm -f "$log.feed"
    mb() { echo "$1" | awk "{printf \"%.1f\", \$1 / 1024}"; }
    echo "RSS (MB): start $(mb "$start_rss"), end $(mb "$now_rss"), max $(mb "$max_rss"); CPU (% of one core): mean $(awk -v a="$sum" -v n="$n" "BEGIN {printf \"%.1f\", a / (n > 0 ? n : 1)}"), max $max_cpu, over $n samples of ${every} s"
    grep -c "dropped" "$log" | sed "s/^/node log lines about dropped input: /"
' sh "$RUNG" "$FEED" "$SECONDS_TOTAL" "$HZ" "$SAMPLE_S"
