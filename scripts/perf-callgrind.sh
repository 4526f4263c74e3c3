#!/usr/bin/env bash
# Instructions per particle-step of the step, whole and per stage, counted by valgrind's
# callgrind (repeatable to the instruction, unlike wall time on a shared machine).
#
#     scripts/perf-callgrind.sh                        # cavity_paper 100 steps, dam_break 50 steps
#     STEPS=20 scripts/perf-callgrind.sh cases/dam_break.toml
#     WCSPH=path/to/wcsph scripts/perf-callgrind.sh    # a given binary (default target/release/wcsph)
#
# For each case it runs, under callgrind, `wcsph run CASE --steps STEPS --output-every 0
# --threads 1` and reads the inclusive counts of callgrind_annotate: the whole step
# (`World::step_with`) and the pair loops (`Ctx::strain_rate`, `Ctx::forces`,
# `Ctx::continuity`, `Ctx::summation`); "rest" is the step less the pair loops (predict, binning,
# EOS, reductions, integration, step report). Each is divided by particles × STEPS.
# Needs valgrind (apt-get install valgrind); a run is ~50× slower under callgrind.
set -euo pipefail
cd "$(dirname "$0")/.."

BIN=${WCSPH:-target/release/wcsph}
command -v valgrind >/dev/null || { echo "perf-callgrind: needs valgrind" >&2; exit 1; }
if [ ! -x "$BIN" ]; then
    cargo build --release -p wcsph
fi
if [ $# -eq 0 ]; then
    set -- cases/cavity_paper.toml cases/dam_break.toml
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

printf '%-26s %9s %6s %14s %10s %10s %10s %10s %10s %10s\n' case particles steps "Ir(step)" "Ir/p-step" strain forces continuity summation rest
for c in "$@"; do
    n=$("$BIN" info "$c" | sed -n 's/^particles: .* = \([0-9][0-9]*\)$/\1/p')
    case "$c" in
        *dam_break*) steps=${STEPS:-50} ;;
        *) steps=${STEPS:-100} ;;
    esac
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
        "$BIN" run "$c" --steps "$steps" --output-every 0 --threads 1 --allow-unstable \
        --out "$tmp/run" >"$tmp/out.txt" 2>"$tmp/vg.txt" || {
        echo "perf-callgrind: $c failed under valgrind" >&2
        cat "$tmp/out.txt" "$tmp/vg.txt" >&2
        exit 1
    }
    callgrind_annotate --inclusive=yes --threshold=100 "$tmp/cg.out" >"$tmp/ann.txt" 2>/dev/null
    # the largest inclusive count of the lines naming a function (its own line)
    incl() {
        awk -v pat="$1" 'index($0, pat) { gsub(",", "", $1); if ($1 + 0 > m) m = $1 + 0 } END { printf "%.0f", m }' "$tmp/ann.txt"
    }
    step=$(incl "WorldIn<R,St>>::step_with")
    strain=$(incl "Ctx<R>>::strain_rate")
    forces=$(incl "Ctx<R>>::forces")
    cont=$(incl "Ctx<R>>::continuity")
    summ=$(incl "Ctx<R>>::summation")
    awk -v c="$c" -v n="$n" -v s="$steps" -v st="$step" -v a="$strain" -v f="$forces" -v k="$cont" -v m="$summ" 'BEGIN {
        d = n * s
        printf "%-26s %9d %6d %14.0f %10.0f %10.0f %10.0f %10.0f %10.0f %10.0f\n", c, n, s, st, st / d, a / d, f / d, k / d, m / d, (st - a - f - k - m) / d
    }'
done
