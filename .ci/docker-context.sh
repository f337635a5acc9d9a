#!/usr/bin/env bash
# There is no Docker engine on the CI machines, so this checks the image's
# build context instead: it copies exactly what the Dockerfile's builder stage
# COPYs into an empty directory and compiles the crate there with --locked.
# A file the crate needs at compile time (include_str!, migrations) that the
# Dockerfile does not copy fails here as it would fail `docker build`.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
context=$(mktemp -d)
trap 'rm -rf "$context"' EXIT
# `COPY src... dest` lines without --from (those copy from another stage).
grep -E '^COPY ' Dockerfile | grep -v -- '--from' | while read -r _ args; do
    read -r -a words <<<"$args"
    dest=${words[-1]}
    unset 'words[-1]'
    for source in "${words[@]}"; do
        # Docker's rules: a directory's contents go into dest; a file goes
        # into dest if dest ends in '/', else it becomes dest.
        if [[ -d "$source" ]]; then
            mkdir -p "$context/$dest"
            cp -r "$source/." "$context/$dest"
        elif [[ "$dest" == */ ]]; then
            mkdir -p "$context/$dest"
            cp "$source" "$context/$dest"
        else
            mkdir -p "$(dirname "$context/$dest")"
            cp "$source" "$context/$dest"
        fi
    done
done
echo "build context: $(cd "$context" && ls | tr '\n' ' ')"
# The dependencies are already checked in the shared target directory; only
# the crate itself is checked again, from the copied context.
(cd "$context" && CARGO_TARGET_DIR="$root/target" cargo check --release --locked --bin tbis)
