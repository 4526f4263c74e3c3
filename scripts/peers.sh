#!/usr/bin/env bash
# wcsph, PySPH and DualSPHysics side by side on the 2-D dam break, on this machine, in one run.
#
#     scripts/peers.sh                    # t_end 0.1 s, one thread each
#     T_END=0.2 scripts/peers.sh
#     PEERS_VENV=/tmp/pysph-venv scripts/peers.sh   # reuse an environment that has pysph
#     WCSPH=path/to/wcsph scripts/peers.sh          # a given binary (default target/release/wcsph)
#     FRONT=1 scripts/peers.sh            # also the surge-front error of both in the same set-up
#     CAVITY=1 scripts/peers.sh           # also PySPH's Re = 100 cavity (TVF, EDAC, 50²) beside
#                                         # wcsph's accurate cavities: sigma and wall time
#     DSPH_REPO=DIR scripts/peers.sh      # DualSPHysics's sources from a git directory of it
#     SKIP_DSPH=1 scripts/peers.sh        # without DualSPHysics
#     DSPH_ROUNDS=5 scripts/peers.sh      # DualSPHysics and wcsph alternated 5 times (the machine's
#                                         # noise): each round, then the median ratio per set-up
#     SKIP_PYSPH=1 scripts/peers.sh       # without PySPH
#
# PySPH is not a dependency of wcsph: without PEERS_VENV the script makes a temporary venv,
# `pip install cython numpy mako pysph` into it (PyPI must be reachable; PySPH builds C
# extensions, so a C compiler is needed; several minutes) and removes it at the end.
#
# Two pairs of runs, both codes serial, output off, to the same end time T_END:
# 1. each code in its own set-up
#    - wcsph: cases/dam_break.toml (1 x 2 m column in a 4 m tank, dx = h = 0.025 m, quintic
#      spline with support 3h, Tait gamma = 7, c0 = 62.6 m/s, artificial viscosity alpha = 0.05,
#      continuity density, collision walls, three wall layers; fixed dt = 0.2 h/c0 = 8.0e-5 s):
#      5138 particles.
#    - PySPH 1.0b2: pysph.examples.dam_break_2d --scheme wcsph --dx 0.025 (the same column and
#      tank width, WCSPH of Monaghan with Tait gamma = 7, c0 = 10 sqrt(2 g 2), alpha = 0.1,
#      Wendland quintic C2 kernel with support 2h, four boundary layers, PEC integrator with
#      adaptive dt from 0.125 x 1.3 dx/c0): 5293 particles. The example sets the particles' h
#      (and mass) from its default spacing 0.03 m whatever --dx is: h = 1.3 x 0.03 = 0.039 m,
#      so at dx = 0.025 m the support is 2h = 3.12 dx (the "Using h = 0.0325" it prints is
#      not what its particles carry; read back from its output files).
# 2. the same set-up: wcsph cases/dam_break_pysph.toml (Wendland C2, h = 0.039 m as PySPH's
#    particles, alpha = 0.1, fixed dt = 0.125 x 1.3 dx/c0 = 6.49e-5 s, wcsph's three wall
#    layers) against PySPH with --no-adaptive-timestep --timestep <that dt> --n-damp 0: the
#    same kernel, support, dt and steps.
# Both run to the same end time T_END with output off; the rate is particles x steps / the
# solver's own wall time (PySPH's "Run took", which leaves out its code generation and
# compilation; wcsph's stepping seconds). PySPH's steps are its acceleration evaluations,
# read from profile_info.csv. The PySPH runs are serial. Then DualSPHysics (section 5).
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
pysph_ok=1
if [ "${SKIP_PYSPH:-0}" = 1 ]; then
    pysph_note="left out (SKIP_PYSPH=1)"
    pysph_ok=0
elif [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import pysph" 2>/dev/null; then
    echo "peers: installing PySPH into $venv (several minutes) ..." >&2
    if ! { "$PY" -m venv "$venv" &&
           "$venv/bin/pip" install -q --upgrade pip wheel setuptools &&
           "$venv/bin/pip" install -q cython numpy mako &&
           "$venv/bin/pip" install -q pysph; } >"$work/pip.log" 2>&1; then
        pysph_note="pip install failed: $(tail -n 3 "$work/pip.log" | tr '\n' ' ')"
        pysph_ok=0
    fi
fi

# pysph_run NAME ARGS...: one timed PySPH run of dam_break_2d to T_END; sets pysph_rate,
# pysph_secs and pysph_note
pysph_run() {
    local name=$1
    shift
    pysph_rate="failed"
    pysph_secs=""
    if "$venv/bin/python" -m pysph.examples.dam_break_2d --dx 0.025 --tf "$T_END" "$@" \
        --disable-output -d "$work/$name" >"$work/$name.txt" 2>&1; then
        local np steps
        pysph_secs=$(sed -n 's/.*Run took: \([0-9.]*\) secs.*/\1/p' "$work/$name.txt" | tail -n 1)
        np=$(awk '/Total:/ { print $2 }' "$work/$name.txt" | tail -n 1)
        steps=$(awk -F, '$3 == "acceleration_eval_0" { print $4 }' "$work/$name/profile_info.csv")
        pysph_rate=$(awk -v n="$np" -v s="$steps" -v t="$pysph_secs" 'BEGIN { printf "%.0f", n * s / t }')
        pysph_note="$np particles, $steps steps, $pysph_secs s"
    else
        pysph_note="the run failed: $(tail -n 3 "$work/$name.txt" | tr '\n' ' ')"
    fi
}

# wcsph_run CASE: one timed wcsph run of CASE to T_END at the case's fixed dt; sets w_rate,
# w_secs, w_note and w_dt
wcsph_run() {
    local case=$1 steps np
    w_dt=$(sed -n 's/^dt = \([0-9.eE+-]*\)$/\1/p' "$case")
    steps=$(awk -v t="$T_END" -v d="$w_dt" 'BEGIN { printf "%d", t / d + 0.5 }')
    "$BIN" run "$case" --steps "$steps" --output-every 0 --threads 1 --json \
        --out "$work/wcsph" >"$work/wcsph.json"
    w_rate=$(sed -n 's/.*"particle_steps_per_second": \([0-9.eE+-]*\).*/\1/p' "$work/wcsph.json")
    w_secs=$(sed -n 's/.*"wall_seconds": \([0-9.eE+-]*\).*/\1/p' "$work/wcsph.json")
    np=$(awk '/"fluid_particles"|"wall_particles"/ { gsub(",", ""); s += $2 } END { print s }' "$work/wcsph.json")
    w_note="$np particles, $steps steps, $w_secs s"
}

ratio() {
    if [ "$2" != "failed" ] && [ -n "$2" ]; then
        awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f x", a / b }'
    else
        echo "-"
    fi
}

echo "2-D dam break to t = $T_END s, one thread each; $(lscpu | sed -n 's/^Model name: *//p')"
printf '%-52s %16s  %s\n' code "particle-steps/s" note

# 1. each code in its own set-up
wcsph_run cases/dam_break.toml
printf '%-52s %16.0f  %s\n' "wcsph cases/dam_break.toml" "$w_rate" "$w_note"
if [ -z "$pysph_note" ]; then
    cd "$work"
    # warm-up: PySPH generates and compiles its extension on the first run of a case
    "$venv/bin/python" -m pysph.examples.dam_break_2d --dx 0.025 --max-steps 2 --tf 1 \
        --disable-output -d "$work/warm" >"$work/warm.txt" 2>&1 || true
    pysph_run own
    cd - >/dev/null
else
    pysph_rate="failed"
fi
printf '%-52s %16s  %s\n' "PySPH 1.0b2 dam_break_2d (adaptive dt)" "$pysph_rate" "$pysph_note"
echo "  wcsph / PySPH, particle-steps/s: $(ratio "$w_rate" "$pysph_rate")"
w_rate_own=$w_rate

# 2. the same set-up: Wendland C2, h = 1.3 dx (support 2h), alpha = 0.1, the same fixed dt
wcsph_run cases/dam_break_pysph.toml
printf '%-52s %16.0f  %s\n' "wcsph cases/dam_break_pysph.toml" "$w_rate" "$w_note"
if [ "$pysph_rate" != "failed" ]; then
    cd "$work"
    pysph_run fixed --no-adaptive-timestep --timestep "$w_dt" --n-damp 0
    cd - >/dev/null
fi
printf '%-52s %16s  %s\n' "PySPH 1.0b2 dam_break_2d (fixed dt $w_dt)" "$pysph_rate" "$pysph_note"
echo "  wcsph / PySPH, particle-steps/s: $(ratio "$w_rate" "$pysph_rate"); wall time to t = $T_END, PySPH / wcsph: $(if [ -n "${pysph_secs:-}" ]; then ratio "$pysph_secs" "$w_secs"; else echo -; fi)"

# 3. (FRONT=1) accuracy in the same set-up: the surge front against Martin & Moyce up to
# T = 2.5, measured the same way for both (wcsph dambreak; scripts/peers_front.py on PySPH's
# output files, written every 50 steps of a fixed-dt run to t = 0.6 s)
if [ "${FRONT:-0}" = 1 ]; then
    echo "surge front vs Martin & Moyce (T <= 2.5), the same set-up:"
    "$BIN" dambreak cases/dam_break_pysph.toml --threads 1 --out "$work/dambreak" \
        | awk '$2 == "Martin" && $5 == "front" && NF == 10 { printf "  wcsph %-13s max %s, rms %s, mean %s\n", $1, $8, $9, $10 }'
    if [ "$pysph_rate" != "failed" ]; then
        cd "$work"
        if "$venv/bin/python" -m pysph.examples.dam_break_2d --dx 0.025 --tf 0.6 \
            --no-adaptive-timestep --timestep "$w_dt" --n-damp 0 --pfreq 50 -d "$work/front" \
            >"$work/front.txt" 2>&1 || [ -n "$(ls "$work/front"/*.npz 2>/dev/null)" ]; then
            cd - >/dev/null
            echo "  PySPH (fixed dt): $("$venv/bin/python" scripts/peers_front.py "$work/front" | tail -n 1)"
        else
            cd - >/dev/null
            echo "  PySPH: the run failed: $(tail -n 3 "$work/front.txt" | tr '\n' ' ')"
        fi
    fi
fi

# 4. (CAVITY=1) the Re = 100 lid-driven cavity at 50², t = 10 L/U, against Ghia et al. (1982):
# PySPH's own example (TVF and EDAC, its defaults) beside wcsph's accurate configurations
# (`wcsph validate --case cavity-re100-accurate` and `--case cavity-re100-delta-plus`), all
# serial; σ of each measured the same way (scripts/peers_cavity.py for PySPH), wall time of
# each run (PySPH: "Run took", without its code generation; wcsph: the run's stepping time).
if [ "${CAVITY:-0}" = 1 ]; then
    echo "lid-driven cavity Re = 100, 50², t = 10, one thread each, against Ghia (sigma_u sigma_v):"
    for case in cavity-re100-accurate cavity-re100-delta-plus; do
        "$BIN" validate --case "$case" --out "$work/$case" >/dev/null 2>&1 || true
        "$PY" - "$case" "$work/$case/validation.csv" <<'PYEOF'
import csv, re, sys
case, path = sys.argv[1], sys.argv[2]
rows = [r for r in csv.DictReader(open(path)) if r["case"] == case and r["metric"].startswith("sigma")]
secs = re.search(r"\(([0-9.]+) s\)", rows[0]["note"]).group(1) if rows else "-"
sig = " ".join(format(float(r["value"]), ".4f") for r in rows)
print(f"  wcsph {case:<26} sigma {sig}  {secs} s")
PYEOF
    done
    if [ "$pysph_ok" = 1 ]; then
        "$venv/bin/pip" install -q matplotlib >/dev/null 2>&1 || true
        for scheme in tvf edac; do
            cd "$work"
            if "$venv/bin/python" -m pysph.examples.cavity --nx 50 --scheme "$scheme" \
                -d "$work/cavity_$scheme" >"$work/cavity_$scheme.txt" 2>&1; then
                cd - >/dev/null
                secs=$(sed -n 's/.*Run took: \([0-9.]*\) secs.*/\1/p' "$work/cavity_$scheme.txt" | tail -n 1)
                echo "  PySPH 1.0b2 cavity --scheme $scheme       sigma $("$venv/bin/python" scripts/peers_cavity.py "$work/cavity_$scheme")  $secs s"
            else
                cd - >/dev/null
                echo "  PySPH cavity --scheme $scheme: the run failed: $(tail -n 3 "$work/cavity_$scheme.txt" | tr '\n' ' ')"
            fi
        done
    fi
fi

# 5. DualSPHysics 5.4 CPU in the same run, 1 and 2 threads: its own CaseDambreakVal2D at
# dp = DSPH_DP (default 0.02 m; scripts/dualsphysics.sh builds the solver outside the project,
# once, 14-40 minutes, from DSPH_REPO or a clone of its public repository), beside wcsph's
# cases/dam_break.toml and the closest wcsph set-up of that case (the same column and dp,
# Wendland C2 with h = 1.414 dp as DualSPHysics, artificial viscosity 0.02, density diffusion
# 0.1, wcsph's collision walls; generated by `wcsph dambreak --n 1/dp`). SKIP_DSPH=1 leaves it out.
if [ "${SKIP_DSPH:-0}" != 1 ]; then
    DSPH_DP=${DSPH_DP:-0.02}
    DSPH_ROUNDS=${DSPH_ROUNDS:-1}
    echo "DualSPHysics 5.4 CPU beside wcsph, 2-D dam break to t = $T_END s:"
    printf '%-52s %7s %16s %10s\n' code threads "particle-steps/s" "seconds"
    if scripts/dualsphysics.sh build >"$work/dsph_build.txt" 2>&1; then
        n_col=$(awk -v d="$DSPH_DP" 'BEGIN { printf "%d", 1 / d + 0.5 }')
        "$BIN" dambreak --n "$n_col" --wall collision --tau-end 0.001 --threads 1 --out "$work/gen" >/dev/null 2>&1 || true
        near="$work/gen/n$n_col/dam_break.toml"
        : >"$work/dsph_ratios.txt"
        for round in $(seq "$DSPH_ROUNDS"); do
            if [ "$DSPH_ROUNDS" -gt 1 ]; then
                echo "round $round of $DSPH_ROUNDS"
            fi
            for threads in 1 2; do
                if line=$(scripts/dualsphysics.sh run "$DSPH_DP" "$T_END" "$threads" 2>"$work/dsph_run.txt"); then
                    read -r d_np d_steps d_secs d_rate <<<"$line"
                    printf '%-52s %7s %16.0f %10.2f  %s particles, %s steps\n' "DualSPHysics CaseDambreakVal2D dp $DSPH_DP" "$threads" "$d_rate" "$d_secs" "$d_np" "$d_steps"
                else
                    d_rate=failed
                    echo "  DualSPHysics, $threads threads: $(tail -n 1 "$work/dsph_run.txt")"
                fi
                for case in cases/dam_break.toml "$near"; do
                    [ -f "$case" ] || continue
                    sets=()
                    if [ "$case" = "$near" ]; then
                        h=$(awk -v d="$DSPH_DP" 'BEGIN { printf "%.6g", 1.414 * d }')
                        sets=(--set sph.kernel=wendland-c2 --set "sph.h=$h" --set sph.alpha=0.02 --set sph.density_diffusion=0.1)
                    fi
                    dt=$(sed -n 's/^dt = \([0-9.eE+-]*\)$/\1/p' "$case")
                    steps=$(awk -v t="$T_END" -v d="$dt" 'BEGIN { printf "%d", t / d + 0.5 }')
                    if "$BIN" run "$case" "${sets[@]}" --steps "$steps" --output-every 0 --threads "$threads" --json \
                        --out "$work/wd" >"$work/wd.json" 2>"$work/wd.txt"; then
                        r=$(sed -n 's/.*"particle_steps_per_second": \([0-9.eE+-]*\).*/\1/p' "$work/wd.json")
                        t=$(sed -n 's/.*"wall_seconds": \([0-9.eE+-]*\).*/\1/p' "$work/wd.json")
                        np=$(awk '/"fluid_particles"|"wall_particles"/ { gsub(",", ""); s += $2 } END { print s }' "$work/wd.json")
                        label="wcsph $(basename "$case")"
                        [ "$case" = "$near" ] && label="wcsph, DualSPHysics's set-up (dp $DSPH_DP, Wendland)"
                        rr=$(ratio "$r" "$d_rate")
                        printf '%-52s %7s %16.0f %10.2f  %s particles, %s steps; / DualSPHysics: %s\n' "$label" "$threads" "$r" "$t" "$np" "$steps" "$rr"
                        if [ "$d_rate" != failed ]; then
                            printf '%s\t%s\t%s\n' "$threads" "$label" "$rr" >>"$work/dsph_ratios.txt"
                        fi
                    else
                        echo "  wcsph $case, $threads threads: $(tail -n 1 "$work/wd.txt")"
                    fi
                done
            done
        done
        if [ "$DSPH_ROUNDS" -gt 1 ] && [ -s "$work/dsph_ratios.txt" ]; then
            echo "wcsph / DualSPHysics per particle-step over $DSPH_ROUNDS alternated rounds (median, lowest, highest):"
            # grouped by thread count and set-up, each group's ratios in increasing order
            sort -t"$(printf '\t')" -k1,1 -k2,2 -k3,3g "$work/dsph_ratios.txt" | awk -F'\t' '
                function flush() { if (n) { m = (n % 2) ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2
                    printf "  %-50s %s thread(s): %.2f x (%.2f-%.2f, %d rounds)\n", key2, key1, m, v[1], v[n], n } }
                $1 != key1 || $2 != key2 { flush(); n = 0; key1 = $1; key2 = $2 }
                { v[++n] = $3 + 0 }
                END { flush() }'
        fi
    else
        echo "  not run: $(tail -n 1 "$work/dsph_build.txt")"
    fi
fi
