#!/usr/bin/env bash
# DualSPHysics 5.4's CPU solver, built from its public repository outside the project, and its
# 2-D dam-break validation case run to a given time (used by scripts/peers.sh).
#
#     scripts/dualsphysics.sh build                 # build (once; cached) and print the bin dir
#     scripts/dualsphysics.sh run DP T_END THREADS  # CaseDambreakVal2D at dp DP to T_END:
#                                                   # prints "particles steps seconds rate"
#
# Where the sources come from: DSPH_REPO, a git directory of DualSPHysics/DualSPHysics that
# holds the commit below (a clone, bare or not, or a mirror); without it the script clones
# https://github.com/DualSPHysics/DualSPHysics (blobs of 4 MiB or more left out) into the cache,
# and says so and exits 2 when that is not reachable. The build (make -f Makefile_cpu,
# COMPILE_CHRONO=NO, no source edits; 14-40 minutes on two cores) and the case files go to
# DSPH_CACHE (default ~/.cache/wcsph-peers/dualsphysics-ef3721a), never into the project. The
# repository's Linux GenCase of v5.4 is one of its largest files; the case is generated with
# GenCase v5.0.229 from the repository's history (the newest under 4 MiB), which the v5.4
# solver loads.
#
# The case: examples/main/01_DamBreak/CaseDambreakVal2D_Def.xml (1 m x 2 m column in a 4 m x
# 3 m tank, Wendland kernel with h = 1.414 dp, DBC walls, Verlet, CFL 0.2, artificial viscosity
# 0.02, Fourtakas density diffusion 0.1) with `dp` set and the gauges removed, so the run is
# compute-bound. The rate is particles x steps / the "Simulation Runtime" of Run.out.
set -euo pipefail

COMMIT=ef3721a861fda961f0e2f9ec4cd317b19de99086         # v5.4.355
GENCASE_BLOB=17bfaa7f7c11f172185ebd6fab6cb7c209a9cb6e   # bin/linux/GenCase_linux64 v5.0.229 at 1dfd0cd
CACHE=${DSPH_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/wcsph-peers/dualsphysics-${COMMIT:0:7}}
SOLVER=$CACHE/bin/DualSPHysics5.4CPU_linux64
GENCASE=$CACHE/bin/GenCase_linux64

fail() {
    echo "dualsphysics: $*" >&2
    exit 2
}

repo() {
    local r=${DSPH_REPO:-}
    if [ -z "$r" ]; then
        r=$CACHE/repo.git
        if [ ! -d "$r" ]; then
            mkdir -p "$CACHE"
            git clone -q --bare --filter=blob:limit=4m https://github.com/DualSPHysics/DualSPHysics "$r" \
                || fail "cannot clone https://github.com/DualSPHysics/DualSPHysics from this machine; set DSPH_REPO to a git directory of it"
        fi
    fi
    git --git-dir="$r" cat-file -e "$COMMIT^{commit}" 2>/dev/null \
        || fail "$r does not hold commit $COMMIT (DualSPHysics v5.4.355)"
    echo "$r"
}

build() {
    if [ -x "$SOLVER" ] && [ -x "$GENCASE" ]; then
        return
    fi
    local r
    r=$(repo)
    mkdir -p "$CACHE/bin"
    rm -rf "$CACHE/src"
    mkdir -p "$CACHE/src"
    # every file of the solver's sources and the case, but those a partial clone or a snapshot
    # lacks (the Chrono library, which COMPILE_CHRONO=NO does not link)
    local skip
    skip=$(git --git-dir="$r" ls-tree -r "$COMMIT" src examples/main/01_DamBreak \
        | awk '{ print $3 }' | git --git-dir="$r" cat-file --batch-check 2>/dev/null \
        | awk '$2 == "missing" { print $1 }' | sort -u)
    local exclude=()
    if [ -n "$skip" ]; then
        while read -r path; do
            exclude+=(":(exclude)$path")
        done < <(git --git-dir="$r" ls-tree -r "$COMMIT" src examples/main/01_DamBreak \
            | awk -v s="$skip" 'BEGIN { n = split(s, a, "\n"); for (i = 1; i <= n; i++) m[a[i]] = 1 } ($3 in m) { print $4 }')
    fi
    # (git archive reports objects outside the paths that a partial clone lacks; harmless)
    git --git-dir="$r" archive "$COMMIT" -- src examples/main/01_DamBreak "${exclude[@]}" 2>"$CACHE/archive.log" \
        | tar -x -C "$CACHE/src" || fail "cannot extract the sources; see $CACHE/archive.log"
    echo "dualsphysics: building the CPU solver in $CACHE (14-40 minutes on two cores) ..." >&2
    (cd "$CACHE/src/src/source" && make -f Makefile_cpu -j"$(nproc)" COMPILE_CHRONO=NO \
        EXECS_DIRECTORY="$CACHE/bin") >"$CACHE/build.log" 2>&1 \
        || fail "the build failed; see $CACHE/build.log"
    git --git-dir="$r" cat-file blob "$GENCASE_BLOB" >"$GENCASE.tmp" \
        || fail "$r lacks the GenCase v5.0.229 blob $GENCASE_BLOB"
    chmod +x "$GENCASE.tmp"
    mv "$GENCASE.tmp" "$GENCASE"
    [ -x "$SOLVER" ] || fail "the build wrote no $SOLVER; see $CACHE/build.log"
}

run_case() {
    local dp=$1 t_end=$2 threads=$3
    local dir=$CACHE/runs/dp$dp-t$t_end-n$threads
    rm -rf "$dir"
    mkdir -p "$dir"
    # dp set, the gauges removed
    python3 - "$CACHE/src/examples/main/01_DamBreak/CaseDambreakVal2D_Def.xml" "$dir/Dam2D_Def.xml" "$dp" <<'PYEOF'
import sys, xml.etree.ElementTree as ET
src, dst, dp = sys.argv[1:]
tree = ET.parse(src)
root = tree.getroot()
root.find("./casedef/geometry/definition").set("dp", dp)
special = root.find("./execution/special")
if special is not None:
    for g in special.findall("gauges"):
        special.remove(g)
tree.write(dst)
PYEOF
    (cd "$dir" && "$GENCASE" Dam2D_Def out/Dam2D -save:+all >gencase.log 2>&1) \
        || fail "GenCase failed; see $dir/gencase.log"
    (cd "$dir" && "$SOLVER" out/Dam2D out/run -ompthreads:"$threads" -tmax:"$t_end" -tout:"$t_end" \
        >solver.log 2>&1) || fail "the solver failed; see $dir/solver.log"
    python3 - "$dir/out/run/Run.out" <<'PYEOF'
import re, sys
text = open(sys.argv[1], errors="replace").read()
def last(pattern):
    m = re.findall(pattern, text)
    if not m:
        sys.exit(f"dualsphysics: no match for {pattern!r} in {sys.argv[1]}")
    return m[-1]
secs = float(last(r"Simulation Runtime\.*:\s*([0-9.]+)"))
np_ = int(last(r"Particles of simulation \(initial\)\.*:\s*([0-9,]+)").replace(",", ""))
steps = int(last(r"Steps of simulation\.*:\s*([0-9,]+)").replace(",", ""))
print(np_, steps, secs, round(np_ * steps / secs))
PYEOF
}

case "${1:-}" in
    build)
        build
        echo "$CACHE/bin"
        ;;
    run)
        [ $# -eq 4 ] || fail "usage: $0 run DP T_END THREADS"
        build
        run_case "$2" "$3" "$4"
        ;;
    *)
        fail "usage: $0 build | run DP T_END THREADS"
        ;;
esac
