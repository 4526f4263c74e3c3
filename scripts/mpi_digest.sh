#!/usr/bin/env bash
# The rank-count digest check: each case below run by the single-process binary and by
# `mpirun -n R` of the MPI build must end with the same summary.json digest, bit for bit, and
# write the same files (particles, probes, forces, controller, log.csv but for its kinetic
# energy); a decomposed run stopped at a checkpoint and resumed on another rank count too.
#   scripts/mpi_digest.sh [RANKS...]        (default: 2 3)
# SERIAL and MPI name the binaries (default target/debug/wcsph and target/mpi/wcsph, built
# here when missing: cargo build -p wcsph --profile test / --features mpi --profile mpi).
set -euo pipefail
cd "$(dirname "$0")/.."
ranks=("$@")
[ ${#ranks[@]} -gt 0 ] || ranks=(2 3)
SERIAL=${SERIAL:-target/debug/wcsph}
MPI=${MPI:-target/mpi/wcsph}
[ -x "$SERIAL" ] || cargo build -q -p wcsph --profile test
[ -x "$MPI" ] || cargo build -q -p wcsph --features mpi --profile mpi
# mpirun refuses root without these (CI containers run as root); oversubscribe: more ranks
# than cores, for correctness only
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe --bind-to none)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
digest() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["final_digest"])' "$1/summary.json"; }
fail=0
# the run directories hold the same files byte for byte: particle dumps, probes, forces,
# controller; log.csv without its kinetic-energy column (summed per rank, then over ranks)
same_files() {
    local a=$1 b=$2 f ok=0
    for f in "$a"/*.csv; do
        f=$(basename "$f")
        if [ "$f" = log.csv ]; then
            cmp -s <(cut -d, -f1,2,4- "$a/$f") <(cut -d, -f1,2,4- "$b/$f") || { echo "FAIL $f differs"; ok=1; }
        else
            cmp -s "$a/$f" "$b/$f" || { echo "FAIL $f differs"; ok=1; }
        fi
    done
    return $ok
}
check() { # name, then the run arguments
    local name=$1; shift
    "$SERIAL" run "$@" --threads 1 --out "$tmp/$name.serial" > "$tmp/$name.serial.log" 2>&1 \
        || { echo "FAIL $name: the single-process run failed"; tail -3 "$tmp/$name.serial.log"; fail=1; return; }
    local want; want=$(digest "$tmp/$name.serial")
    for r in "${ranks[@]}"; do
        if "${MPIRUN[@]}" -n "$r" "$MPI" run "$@" --threads 1 --out "$tmp/$name.$r" > "$tmp/$name.$r.log" 2>&1; then
            local got; got=$(digest "$tmp/$name.$r")
            if [ "$got" != "$want" ]; then
                echo "FAIL $name  -n $r  $got (single process $want)"; fail=1
            elif ! same_files "$tmp/$name.serial" "$tmp/$name.$r"; then
                fail=1
            else
                echo "ok   $name  -n $r  $got, outputs identical"
            fi
        else
            echo "FAIL $name -n $r: the run failed"; tail -5 "$tmp/$name.$r.log"; fail=1
        fi
    done
}
check dam-collision cases/dam_break.toml --wall collision --steps 300
check dam-lj cases/dam_break.toml --wall lennard-jones --steps 300
check cavity cases/cavity_re100_accurate.toml --steps 200
check cavity-lj cases/cavity_re100_accurate.toml --wall lennard-jones --steps 200
# a surge across the slabs: the counts drift and the slabs are re-cut (4 times at -n 4)
check dam-surge cases/dam_break.toml --wall collision --steps 4000
check dam-f64 cases/dam_break.toml --wall collision --steps 100 --f64
check taylor-green cases/taylor_green.toml --steps 200
check channel-collision cases/square_cylinder_fringe_8.toml --wall collision --steps 100
check channel-lj cases/square_cylinder_fringe_8.toml --wall lennard-jones --steps 100
# stop a decomposed run at a checkpoint and finish it on another rank count
"$SERIAL" run cases/dam_break.toml --wall collision --steps 300 --threads 1 --out "$tmp/res.serial" > /dev/null 2>&1
want=$(digest "$tmp/res.serial")
"${MPIRUN[@]}" -n "${ranks[0]}" "$MPI" run cases/dam_break.toml --wall collision --steps 300 --threads 1 \
    --checkpoint-every 150 --out "$tmp/res" > /dev/null 2>&1
rm -f "$tmp/res/summary.json"
r_last=${ranks[${#ranks[@]}-1]}
if "${MPIRUN[@]}" -n "$r_last" "$MPI" resume "$tmp/res" --threads 1 > "$tmp/res.log" 2>&1; then
    got=$(digest "$tmp/res")
    if [ "$got" = "$want" ]; then echo "ok   resume  -n ${ranks[0]} -> -n $r_last  $got"; else echo "FAIL resume  $got (single process $want)"; fail=1; fi
else
    echo "FAIL resume: the resumed run failed"; tail -5 "$tmp/res.log"; fail=1
fi
exit $fail
