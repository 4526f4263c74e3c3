#!/usr/bin/env bash
# Final-state digests of two wcsph binaries over every case in cases/ and four variants (f32,
# --f64, --sort-every 7, --wall lennard-jones), STEPS steps each (default 60): the check behind
# "digests unchanged" in commit messages.
#
#     scripts/digests.sh OLD_BINARY [NEW_BINARY]     # NEW defaults to target/release/wcsph
#     STEPS=200 scripts/digests.sh /tmp/old/target/release/wcsph
#     NEW_ARGS="--threads 2" scripts/digests.sh OLD NEW   # extra arguments for NEW only
#
# An old binary: `git worktree add /tmp/old REV && (cd /tmp/old && cargo build --release -p
# wcsph)`. Prints each combination whose digests differ (or that produced none) and a summary;
# exits 1 if any differ.
set -euo pipefail
cd "$(dirname "$0")/.."

old=${1:?usage: scripts/digests.sh OLD_BINARY [NEW_BINARY]}
new=${2:-target/release/wcsph}
steps=${STEPS:-60}
read -r -a new_args <<< "${NEW_ARGS:-}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

digest() {
    "$1" run "$2" --steps "$steps" --output-every 0 --json --allow-unstable --out "$tmp/run" \
        "${@:3}" 2>/dev/null | sed -n 's/.*"final_digest": *"\([0-9a-f]*\)".*/\1/p'
}

n=0
bad=0
for c in cases/*.toml; do
    for variant in "" "--f64" "--sort-every 7" "--wall lennard-jones"; do
        # shellcheck disable=SC2086
        a=$(digest "$old" "$c" $variant)
        # shellcheck disable=SC2086
        b=$(digest "$new" "$c" $variant "${new_args[@]}")
        n=$((n + 1))
        if [ -z "$a" ] || [ "$a" != "$b" ]; then
            echo "differ: $c ${variant:-(f32)}: ${a:-none} ${b:-none}"
            bad=$((bad + 1))
        fi
    done
done
echo "digests: $n combinations, $bad differ ($steps steps each)"
[ "$bad" -eq 0 ]
