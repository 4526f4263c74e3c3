#!/usr/bin/env bash
# Cost of each scalar backend of the core, as instructions per particle-step counted by
# valgrind's callgrind on the host (repeatable to the instruction; wall time is not), for
# docs/embedded.md.
#
# For each backend X it runs, under callgrind,
#     wcsph backends CASE --only X --steps STEPS --no-reference
# and the same with --steps 0 (loading, building the world, sampling the probes: everything
# but the stepping), and prints (Ir(STEPS) - Ir(0)) / (particles × STEPS). It also prints the
# backend's stepping seconds from one ordinary run (the `seconds` column of `wcsph backends`).
#
#     scripts/backend-costs.sh                      # cases/cavity_liu.toml, 200 steps, all four
#     STEPS=50 BACKENDS="f32 fixed" scripts/backend-costs.sh cases/cavity_paper.toml
#     WCSPH=path/to/wcsph scripts/backend-costs.sh  # a given binary (default target/release/wcsph)
#
# Needs valgrind (apt-get install valgrind). Under callgrind a run is ~50-100× slower: all four
# backends at 200 steps of the Liu cavity take several minutes.
set -euo pipefail
cd "$(dirname "$0")/.."

CASE=${1:-cases/cavity_liu.toml}
STEPS=${STEPS:-200}
BACKENDS=${BACKENDS:-"f64 f32 micromath fixed"}
BIN=${WCSPH:-target/release/wcsph}

command -v valgrind >/dev/null || { echo "backend-costs: needs valgrind (apt-get install valgrind)" >&2; exit 1; }
if [ ! -x "$BIN" ]; then
    cargo build --release -p wcsph
fi
[ "$STEPS" -gt 0 ] || { echo "backend-costs: STEPS must be at least 1" >&2; exit 1; }

n=$("$BIN" info "$CASE" | sed -n 's/^particles: .* = \([0-9][0-9]*\)$/\1/p')
[ -n "$n" ] || { echo "backend-costs: cannot read the particle count of $CASE" >&2; exit 1; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# ir BACKEND STEPS: instructions executed by the whole process (callgrind's "Collected").
ir() {
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
        "$BIN" backends "$CASE" --only "$1" --steps "$2" --no-reference >"$tmp/out.txt" 2>"$tmp/vg.txt" || {
        echo "backend-costs: $1 failed under valgrind:" >&2
        cat "$tmp/out.txt" "$tmp/vg.txt" >&2
        exit 1
    }
    sed -n 's/^==[0-9]*== Collected : \([0-9][0-9]*\)$/\1/p' "$tmp/vg.txt" | tail -n 1
}

echo "case: $CASE ($n particles), $STEPS steps; valgrind $(valgrind --version | sed 's/valgrind-//')"
printf '%-10s %16s %14s %14s %10s %10s  %s\n' backend "Ir($STEPS steps)" "Ir(0 steps)" "Ir/particle-step" "wall s" "ms/step" note
for b in $BACKENDS; do
    full=$(ir "$b" "$STEPS")
    base=$(ir "$b" 0)
    per=$(awk -v f="$full" -v z="$base" -v n="$n" -v s="$STEPS" 'BEGIN { printf "%.0f", (f - z) / (n * s) }')
    # one ordinary run for the wall time and the outcome (a blow-up shows in the note)
    line=$("$BIN" backends "$CASE" --only "$b" --steps "$STEPS" --no-reference | awk -v b="$b" '$1 == b')
    secs=$(echo "$line" | awk '{ print $3 }')
    done_steps=$(echo "$line" | awk '{ print $2 }')
    note=$(echo "$line" | awk '{ s = ""; for (i = 9; i <= NF; i++) s = s (i > 9 ? " " : "") $i; print s }')
    ms=$(awk -v t="$secs" -v s="$done_steps" 'BEGIN { if (s > 0) printf "%.2f", 1000 * t / s; else print "-" }')
    if [ "$done_steps" != "$STEPS" ]; then
        note="stopped at step $done_steps: $note"
    fi
    printf '%-10s %16s %14s %14s %10s %10s  %s\n' "$b" "$full" "$base" "$per" "$secs" "$ms" "$note"
done
