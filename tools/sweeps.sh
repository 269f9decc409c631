#!/usr/bin/env bash
# Regenerates every sweep that chapter 5's second page quotes, with the settings and seeds
# each was made with, into book/pages/figures/ch05/sweeps/: the tables of tools/sweep.sh
# (each row names its flags, scene, seeds, threads and commit), the brightness drift of
# tools/mean_drift.sh, and one door-ajar run's summary.json. Every render is on one thread
# (RAYON_NUM_THREADS=1, timed in CPU seconds) and SWEEPS_JOBS sweeps (default 2, one per
# core) run side by side, the costliest first; all of them take about 12 minutes of CPU.
# A sweep's table reaches the book only when the sweep succeeded. SWEEPS_UNTIL=HH:MM (or
# anything `date -d` reads) starts no sweep after that time: those left are named at the
# end, and their tables stay as they were.
#
#     bash tools/sweeps.sh               every sweep
#     bash tools/sweeps.sh NAME ...      only those (the names of the tables, without .json)
#     bash tools/sweeps.sh --list        the names, costliest first
#     bash tools/sweeps.sh --print NAME  the sweep's settings, without running it
#
# The references are those of tools/mitsuba_reference.py, one folder per scene,
# SCENE-128x128, in $MITSUBA_REFERENCES (default ~/.cache/metropolis/mitsuba); the runs
# go to $SWEEPS_OUT (default out/sweeps/), the tables to $SWEEPS_DEST (default the book's).
set -euo pipefail
cd "$(dirname "$0")/.."
refs=${MITSUBA_REFERENCES:-$HOME/.cache/metropolis/mitsuba}
dest=${SWEEPS_DEST:-book/pages/figures/ch05/sweeps}
work=${SWEEPS_OUT:-out/sweeps}
export RAYON_NUM_THREADS=1

# The sweeps, the costliest first (each one's CPU seconds in its last run, all seeds)
names=(
    doubling_glass_pssmlt_bdpt      # 76
    mean_drift                      # about 150
    chains_glass_mmlt_64            # 36
    chains_glass_mmlt_16            # 29
    direct_spp_glass_mmlt_16        # 28
    perturbation_sizes_glass_mlt_32 # 25
    chains_glass_mlt_64             # 22
    direct_door-ajar_pss            # 21
    chains_glass_pssmlt_4           # 17
    chains_glass_mlt_16             # 16
    direct_cornell-glass_pss        # 16
    bootstrap_glass_mmlt_16         # 15
    chains_door-ajar_mlt_16         # 15
    large_step_cornell-glass_mlt_32 # 14
    large_step_door-ajar_mlt_32     # 14
    direct_door-ajar_mlt_32         # 14
    direct_spp_glass_pssmlt_4       # 13
    direct_cornell-box_pss          # 12
    direct_cornell-glass_mlt_32     # 12
    large_step_cornell-box_mlt_32   # 11
    direct_cornell-box_mlt_32       # 10
    chains_door-ajar_mlt_4          # 10, and door-ajar_mlt_4_defaults_seed1.json
    bootstrap_glass_mlt_16          # 9
    bootstrap_glass_pssmlt_4        # 9
)

# sweep NAME SCENE SEEDS 'LABEL|FLAGS' ...: tools/sweep.sh on SCENE ("" for the embedded
# Cornell box) against its reference, the table copied to $dest/NAME.json
sweep() {
    local name=$1 scene=$2 seeds=$3 reference
    shift 3
    reference=$refs/$(basename "${scene:-cornell-box}")-128x128
    if [ -n "${print:-}" ]; then
        echo "$name: scene '${scene}', $seeds seeds, against $reference"
        printf '    %s\n' "$@"
        return
    fi
    rm -rf "${work:?}/$name"
    bash tools/sweep.sh "$work/$name" "$reference" "$scene" "$seeds" "$@"
    cp "$work/$name/sweep.json" "$dest/$name.json"
}

# The settings of one integrator at one budget: SETTINGS 'LABEL|EXTRA FLAGS' ... with
# BASE the flags they share
with() {
    local base=$1 s
    shift
    for s in "$@"; do
        settings+=("${s%%|*}|$base ${s#*|}")
    done
}

# The scene a sweep's name names: "" (the embedded Cornell box) for cornell-box,
# scenes/cornell-glass for glass, scenes/door-ajar for door-ajar
scene_of() {
    case $1 in
    *cornell-box*) echo "" ;;
    *glass*) echo scenes/cornell-glass ;;
    *door-ajar*) echo scenes/door-ajar ;;
    *)
        echo "sweep '$1': its name names no scene (cornell-box, glass, door-ajar)" >&2
        return 2
        ;;
    esac
}

# PSSMLT's sweeps measure its chains on every path (on a scene with a specular surface its
# default is to leave the paths without a specular vertex to the path tracer on the side)
all_paths() {
    [ "$1" = pssmlt ] && echo "--chain-paths all" || true
}

# Runs the sweep $1
one() {
    local name=$1 integrator mpp scene chains n
    settings=()
    [ "$name" = mean_drift ] || scene=$(scene_of "$name") || return
    case $name in
    doubling_glass_pssmlt_bdpt)
        # PSSMLT's mutations against BDPT's samples, doubling, interleaved
        for n in 1 2 4 8 16 32; do
            settings+=("pssmlt $n mpp|--integrator pssmlt --chain-paths all --mutations-per-pixel $n"
                "bdpt $n spp|--integrator bdpt --spp $n")
        done
        sweep "$name" "$scene" 3 "${settings[@]}"
        ;;
    mean_drift)
        [ -z "${print:-}" ] || { echo "mean_drift: tools/mean_drift.sh OUT $refs"; return; }
        rm -rf "${work:?}/mean_drift"
        bash tools/mean_drift.sh "$work/mean_drift" "$refs"
        cp "$work/mean_drift/drift.json" "$dest/mean_drift.json"
        ;;
    chains_glass_*)
        # Many short chains against few long ones at equal mutations (tools/chain_trade.sh),
        # relative to 1,024 chains; at 64 mutations per pixel only 1,024 chains and more
        integrator=${name#chains_glass_}
        mpp=${integrator##*_}
        integrator=${integrator%_*}
        chains=(1024 64 256 4096 16384)
        [ "$mpp" = 64 ] && chains=(1024 4096 16384)
        for n in "${chains[@]}"; do
            settings+=("chains=$n|--integrator $integrator $(all_paths "$integrator") --mutations-per-pixel $mpp --chains $n")
        done
        n=3
        [ "$mpp" = 64 ] && n=2
        sweep "$name" "$scene" $n "${settings[@]}"
        ;;
    direct_spp_glass_pssmlt_4)
        # The direct pass's samples per pixel around the default (8), relative to it
        with "--integrator pssmlt --chain-paths all --mutations-per-pixel 4" \
            "direct-spp=8|--direct-spp 8" "direct-spp=2|--direct-spp 2" \
            "direct-spp=4|--direct-spp 4" "direct-spp=16|--direct-spp 16"
        sweep "$name" "$scene" 3 "${settings[@]}"
        ;;
    direct_spp_glass_mmlt_16)
        with "--integrator mmlt --mutations-per-pixel 16" \
            "direct-spp=16|--direct-spp 16" "direct-spp=4|--direct-spp 4" \
            "direct-spp=8|--direct-spp 8" "direct-spp=32|--direct-spp 32"
        sweep "$name" "$scene" 3 "${settings[@]}"
        ;;
    direct_*_pss)
        # PSSMLT and MMLT with and without the direct pass, at their defaults
        with "--integrator pssmlt --chain-paths all --mutations-per-pixel 4" \
            "pssmlt no direct pass|--direct-spp 0" "pssmlt default|"
        with "--integrator mmlt --mutations-per-pixel 16" \
            "mmlt no direct pass|--direct-spp 0" "mmlt default|"
        sweep "$name" "$scene" 3 "${settings[@]}"
        ;;
    direct_*_mlt_32)
        # MLT without the direct pass, with a quarter of its mutations per pixel in
        # path-tracer samples, and with half (the default), relative to none
        with "--integrator mlt --mutations-per-pixel 32" \
            "no direct pass|--direct-spp 0" "a quarter|--direct-spp 8" "half (default)|"
        sweep "$name" "$scene" 2 "${settings[@]}"
        ;;
    large_step_*_mlt_32)
        # MLT with the large step as a mutation, relative to without
        with "--integrator mlt --mutations-per-pixel 32" \
            "without|" "weight 0.1|--large-step 0.1" "weight 0.3|--large-step 0.3"
        sweep "$name" "$scene" 2 "${settings[@]}"
        ;;
    perturbation_sizes_glass_mlt_32)
        # The perturbations' largest steps around Veach's
        with "--integrator mlt --mutations-per-pixel 32" "default|" \
            "caustic_theta2=0.3|--caustic-max-angle 0.3" "caustic_theta2=1|--caustic-max-angle 1" \
            "lens_r2=0.02|--lens-max-step 0.02" "lens_r2=0.15|--lens-max-step 0.15"
        sweep "$name" "$scene" 2 "${settings[@]}"
        ;;
    bootstrap_glass_*)
        # The bootstrap's size, relative to 100,000 samples
        integrator=${name#bootstrap_glass_}
        mpp=${integrator##*_}
        integrator=${integrator%_*}
        with "--integrator $integrator $(all_paths "$integrator") --mutations-per-pixel $mpp" \
            "bootstrap=100000|--bootstrap 100000" "bootstrap=30000|--bootstrap 30000" \
            "bootstrap=10000|--bootstrap 10000"
        sweep "$name" "$scene" 2 "${settings[@]}"
        ;;
    chains_door-ajar_mlt_*)
        # MLT's chains and bootstrap on door-ajar, relative to the defaults
        mpp=${name##*_}
        with "--integrator mlt --mutations-per-pixel $mpp" "defaults|" \
            "1024 chains|--chains 1024" "100000 bootstrap|--bootstrap 100000" \
            "1024 chains, 100000 bootstrap, no direct|--chains 1024 --bootstrap 100000 --direct-spp 0"
        sweep "$name" "$scene" 2 "${settings[@]}"
        # The chain cap's numbers: the defaults' first seed
        if [ "$mpp" = 4 ] && [ -z "${print:-}" ]; then
            cp "$work/$name/defaults/1/summary.json" "$dest/door-ajar_mlt_4_defaults_seed1.json"
        fi
        ;;
    *)
        echo "unknown sweep '$name' (bash tools/sweeps.sh --list names them)" >&2
        return 2
        ;;
    esac
}

if [ "${1:-}" = --list ]; then
    printf '%s\n' "${names[@]}"
    exit 0
fi
if [ "${1:-}" = --print ]; then
    print=1
    one "${2:?the name of a sweep}"
    exit 0
fi
if [ "${1:-}" = --one ]; then
    if [ -n "${SWEEPS_UNTIL:-}" ] && [ "$(date +%s)" -gt "$(date -d "$SWEEPS_UNTIL" +%s)" ]; then
        echo "$2 not started: past $SWEEPS_UNTIL" >&2
        touch "$work/$2.skipped"
        exit 0
    fi
    start=$(date +%s)
    one "$2" >"$work/$2.log" 2>&1 || { echo "$2 failed: see $work/$2.log" >&2; exit 1; }
    echo "$2 done in $(($(date +%s) - start)) s" >&2
    exit 0
fi
known=" ${names[*]} "
if [ $# -gt 0 ]; then
    names=("$@")
fi
for name in "${names[@]}"; do
    case $known in
    *" $name "*) ;;
    *) echo "unknown sweep '$name' (bash tools/sweeps.sh --list names them)" >&2; exit 2 ;;
    esac
done
for scene in cornell-box cornell-glass door-ajar; do
    [ -f "$refs/$scene-128x128/reference.exr" ] || {
        echo "no Mitsuba reference in $refs/$scene-128x128 (tools/mitsuba_reference.py)" >&2
        exit 2
    }
done
# One binary for every sweep, and the commit it was built from
cargo build --quiet --release --bin ch05_mlt
export CH05_MLT=target/release/ch05_mlt
CH05_MLT_COMMIT=$(git rev-parse --short HEAD)
git diff --quiet HEAD -- src Cargo.toml Cargo.lock || CH05_MLT_COMMIT=$CH05_MLT_COMMIT-modified
export CH05_MLT_COMMIT
mkdir -p "$work" "$dest"
rm -f "$work"/*.skipped
[ -z "${SWEEPS_UNTIL:-}" ] || date -d "$SWEEPS_UNTIL" >/dev/null
printf '%s\n' "${names[@]}" | xargs -P "${SWEEPS_JOBS:-2}" -I{} bash "$0" --one {}
skipped=$(cd "$work" && ls -- *.skipped 2>/dev/null | sed 's/\.skipped$//' | tr "\n" " ") || true
if [ -n "$skipped" ]; then
    echo "not remade (past $SWEEPS_UNTIL): $skipped" >&2
    exit 3
fi
