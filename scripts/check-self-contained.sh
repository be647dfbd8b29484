#!/usr/bin/env bash
# Fails when a source file, script, config or doc of the repository names a path outside it:
# a `../shared` folder, or a path from a crate that climbs above the workspace root. The
# dynamic check is scripts/standalone.sh, which runs the suite with nothing beside the copy.
set -euo pipefail
cd "$(dirname "$0")/.."
found=$(git ls-files -z --cached --others --exclude-standard -- '*.rs' '*.md' '*.toml' '*.sh' '*.xml' '*.py' Makefile .ci/run \
    | xargs -0 grep -nE '\.\./shared|CARGO_MANIFEST_DIR[^;]*"/\.\./\.\./\.\./' -- 2>/dev/null \
    | grep -v '^scripts/check-self-contained.sh:' || true)
if [ -n "$found" ]; then
    echo "error: these lines point outside the repository; copy the data into tests/data and refer to it there:" >&2
    echo "$found" >&2
    exit 1
fi
echo "self-contained: no path outside the repository in the sources, scripts or docs"
