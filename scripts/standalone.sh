#!/usr/bin/env bash
# Runs a command in a copy of this repository inside an empty temporary folder, so that any
# file the command reads from beside the repository (a sibling checkout, ../data, ...) is
# missing and the command fails instead of passing by accident.
#
#   scripts/standalone.sh make test
#
# The copy holds the tracked files and the untracked ones git does not ignore (so uncommitted
# work is checked too), nothing else; it is removed afterwards. CARGO_TARGET_DIR, when set, is
# kept, so a warm build can be reused.
set -euo pipefail
if [ "$#" -eq 0 ]; then
    echo "usage: scripts/standalone.sh COMMAND [ARGS...]" >&2
    exit 2
fi
repo=$(cd "$(dirname "$0")/.." && pwd)
outer=$(mktemp -d "${TMPDIR:-/tmp}/rung-standalone.XXXXXX")
trap 'rm -rf "$outer"' EXIT
copy="$outer/rung"
mkdir "$copy"
(cd "$repo" && git ls-files -z --cached --others --exclude-standard | while IFS= read -r -d '' f; do
    [ -e "$f" ] && printf '%s\0' "$f"
done | xargs -0 cp --parents -t "$copy")
echo "running '$*' in $copy (a copy of $repo with nothing beside it)"
cd "$copy"
"$@"
