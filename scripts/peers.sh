#!/usr/bin/env bash
# wcsph and PySPH side by side on the 2-D dam break, on this machine, in one run.
#
#     scripts/peers.sh                    # t_end 0.1 s, one thread each
#     T_END=0.2 scripts/peers.sh
#     PEERS_VENV=/tmp/pysph-venv scripts/peers.sh   # reuse an environment that has pysph
#     WCSPH=path/to/wcsph scripts/peers.sh          # a given binary (default target/release/wcsph)
#
# PySPH is not a dependency of wcsph: without PEERS_VENV the script makes a temporary venv,
# `pip install cython numpy mako pysph` into it (PyPI must be reachable; PySPH builds C
# extensions, so a C compiler is needed; several minutes) and removes it at the end.
#
# The cases, matched as far as the two codes allow:
# - wcsph: cases/dam_break.toml (1 x 2 m column in a 4 m tank, dx = h = 0.025 m, quintic
#   spline with support 3h, Tait gamma = 7, c0 = 62.6 m/s, artificial viscosity alpha = 0.05,
#   continuity density, collision walls, three wall layers; fixed dt = 0.2 h/c0 = 8.0e-5 s):
#   5138 particles.
# - PySPH 1.0b2: pysph.examples.dam_break_2d --scheme wcsph --dx 0.025 (the same column and
#   tank width, WCSPH of Monaghan with Tait gamma = 7, c0 = 10 sqrt(2 g 2), alpha = 0.1,
#   Wendland quintic C2 kernel with h = 1.3 dx (support 2h), two boundary layers, PEC
#   integrator with adaptive dt from 0.125 h/c0): 5293 particles.
# Both run to the same end time T_END with output off; the rate is particles x steps / the
# solver's own wall time (PySPH's "Run took", which leaves out its code generation and
# compilation; wcsph's stepping seconds). PySPH's steps are its acceleration evaluations,
# read from profile_info.csv. Runs are serial. DualSPHysics cannot be built here (its sources
# are not reachable from this machine); its figures, measured on the same machine kind, are
# quoted from the project's peers notes with their settings.
set -euo pipefail
cd "$(dirname "$0")/.."

T_END=${T_END:-0.1}
BIN=${WCSPH:-target/release/wcsph}
PY=${PYTHON:-python3}

if [ ! -x "$BIN" ]; then
    cargo build --release -p wcsph
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
venv=${PEERS_VENV:-$work/venv}

pysph_rate="failed"
pysph_note=""
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import pysph" 2>/dev/null; then
    echo "peers: installing PySPH into $venv (several minutes) ..." >&2
    if ! { "$PY" -m venv "$venv" &&
           "$venv/bin/pip" install -q --upgrade pip wheel setuptools &&
           "$venv/bin/pip" install -q cython numpy mako &&
           "$venv/bin/pip" install -q pysph; } >"$work/pip.log" 2>&1; then
        pysph_note="pip install failed: $(tail -n 3 "$work/pip.log" | tr '\n' ' ')"
    fi
fi

if [ -z "$pysph_note" ]; then
    cd "$work"
    # warm-up: PySPH generates and compiles its extension on the first run of a case
    "$venv/bin/python" -m pysph.examples.dam_break_2d --dx 0.025 --max-steps 2 --tf 1 \
        --disable-output -d "$work/warm" >"$work/warm.txt" 2>&1 || true
    if "$venv/bin/python" -m pysph.examples.dam_break_2d --dx 0.025 --tf "$T_END" \
        --disable-output -d "$work/run" >"$work/run.txt" 2>&1; then
        secs=$(sed -n 's/.*Run took: \([0-9.]*\) secs.*/\1/p' "$work/run.txt" | tail -n 1)
        np=$(awk '/Total:/ { print $2 }' "$work/run.txt" | tail -n 1)
        steps=$(awk -F, '$3 == "acceleration_eval_0" { print $4 }' "$work/run/profile_info.csv")
        pysph_rate=$(awk -v n="$np" -v s="$steps" -v t="$secs" 'BEGIN { printf "%.0f", n * s / t }')
        pysph_note="$np particles, $steps steps, $secs s"
    else
        pysph_note="the run failed: $(tail -n 3 "$work/run.txt" | tr '\n' ' ')"
    fi
    cd - >/dev/null
fi

dt=$(sed -n 's/^dt = \([0-9.eE+-]*\)$/\1/p' cases/dam_break.toml)
steps=$(awk -v t="$T_END" -v d="$dt" 'BEGIN { printf "%d", t / d + 0.5 }')
"$BIN" run cases/dam_break.toml --steps "$steps" --output-every 0 --threads 1 --json \
    --out "$work/wcsph" >"$work/wcsph.json"
w_rate=$(sed -n 's/.*"particle_steps_per_second": \([0-9.eE+-]*\).*/\1/p' "$work/wcsph.json")
w_secs=$(sed -n 's/.*"wall_seconds": \([0-9.eE+-]*\).*/\1/p' "$work/wcsph.json")
w_np=$(awk '/"fluid_particles"|"wall_particles"/ { gsub(",", ""); s += $2 } END { print s }' "$work/wcsph.json")

echo "2-D dam break to t = $T_END s, one thread each; $(lscpu | sed -n 's/^Model name: *//p')"
printf '%-34s %16s  %s\n' code "particle-steps/s" note
printf '%-34s %16.0f  %s\n' "wcsph (cases/dam_break.toml)" "$w_rate" "$w_np particles, $steps steps, $w_secs s"
printf '%-34s %16s  %s\n' "PySPH 1.0b2 dam_break_2d wcsph" "$pysph_rate" "$pysph_note"
if [ "$pysph_rate" != "failed" ]; then
    awk -v a="$w_rate" -v b="$pysph_rate" 'BEGIN { printf "wcsph / PySPH: %.2f x\n", a / b }'
fi
echo "DualSPHysics 5.4 CPU (quoted, not run here: docs in ../shared/reference/peers.md):"
echo "  2-D dam break, Wendland, DBC, Verlet, dp 0.02 m: 5501 particles, 1.26 M particle-steps/s on 1 thread"
echo "  dp 0.01 m: 21001 particles, 1.23 M; dp 0.005 m: 82001 particles, 1.36 M"
awk -v a="$w_rate" 'BEGIN { printf "wcsph / DualSPHysics (5.5k, 1 thread): %.2f x\n", a / 1.26e6 }'
