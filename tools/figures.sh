#!/usr/bin/env bash
# Regenerates the book's figures and numbers: runs each chapter binary with the settings the
# book quotes, writing into book/pages/figures/, then deletes what no page shows (the PNG
# copies of SVG charts, EXR images, cached reference images), keeping every summary.json and
# CSV table. Timings in the new summaries will differ from the book's; every other number
# depends only on the seed.
#
#     bash tools/figures.sh              every chapter (chapter 5 takes by far the longest)
#     bash tools/figures.sh ch01 ch03    only those chapters
#
# Chapter 5's sweeps (book/pages/figures/ch05/sweeps/) are tools/sweeps.sh's, and the
# appendix's benchmarks and instruction counts (book/pages/figures/speed/) those of
# `cargo bench` (--bench mutations, tracer and bvh) and tools/instructions.sh, each with the
# summary variable its header names.
set -euo pipefail
cd "$(dirname "$0")/.."
figures=book/pages/figures

run() { # run BINARY OUT_SUBDIR [ARGS...]
    local bin=$1 dir=$figures/$2
    shift 2
    echo "== $bin $* -> $dir" >&2
    cargo run --quiet --release --bin "$bin" -- --quiet --out "$dir" "$@"
}

# Deletes the files under $1 that no page of the book names, except summaries and CSVs
prune() {
    local f rel
    find "$figures/$1" -type f | while read -r f; do
        rel=${f#book/pages/}
        case $f in *.json | *.csv) continue ;; esac
        grep -rqF -- "$rel" book/pages/*.md || rm -- "$f"
    done
}

chapters=("$@")
[ ${#chapters[@]} -gt 0 ] || chapters=(ch01 ch02 ch03 ch04 ch05)
for ch in "${chapters[@]}"; do
    case $ch in
    ch01) run ch01_two_state ch01 ;;
    ch02) run ch02_one_dimension ch02 ;;
    ch03) run ch03_motion_blur ch03 ;;
    ch04) run ch04_exponential ch04 ;;
    ch05)
        # The independent Mitsuba 3 references (tools/mitsuba_reference.py), when they have
        # been rendered into $MITSUBA_REFERENCES
        refs=${MITSUBA_REFERENCES:-$HOME/.cache/metropolis/mitsuba}
        # Chapter 5, first page: the renderer's images (the commands it lists), each with its
        # RMSE and error image against the reference (door-ajar's errors on a scale 4 times
        # wider, as in its comparison below)
        for scene in cornell cornell-glass door-ajar; do
            args=()
            [ $scene = cornell ] || args=(--scene scenes/$scene)
            name=${scene}
            [ $scene = door-ajar ] && big=512 || big=256
            reference=$refs/$scene-128x128
            [ $scene = cornell ] && reference=$refs/cornell-box-128x128
            if [ -f "$reference/reference.exr" ]; then
                args+=(--mitsuba-reference "$reference")
                [ $scene = door-ajar ] && args+=(--error-scale 1)
            else
                echo "no Mitsuba reference in $reference: no error images for $scene" >&2
            fi
            run ch05_mlt ch05/path_$name --integrator path --spp 64 "${args[@]}"
            run ch05_mlt ch05/bdpt_$name --integrator bdpt --spp 64 "${args[@]}"
            run ch05_mlt ch05/path_${name}_$big --integrator path --spp $big "${args[@]}"
        done
        # Second page: MLT's default run and the three comparisons. These measure against the
        # Mitsuba references when there are any, and else against a long BDPT render of their
        # own.
        against() { # against REFERENCE_FOLDER BDPT_SPP: sets ref=(the reference's flags)
            if [ -f "$refs/$1/reference.exr" ]; then
                ref=(--mitsuba-reference "$refs/$1")
            else
                echo "no Mitsuba reference in $refs/$1: a BDPT reference instead" >&2
                ref=(--reference-spp "$2")
            fi
        }
        run ch05_mlt ch05/mlt_cornell
        against cornell-box-128x128 4096
        run ch05_mlt ch05/compare_cornell --compare "${ref[@]}" --max-seconds 16 --equal-time 4
        against cornell-glass-128x128 2048
        run ch05_mlt ch05/compare_glass --compare --scene scenes/cornell-glass "${ref[@]}" \
            --max-seconds 16 --equal-time 4
        against door-ajar-128x128 2048
        run ch05_mlt ch05/compare_door --compare --scene scenes/door-ajar "${ref[@]}" \
            --max-seconds 16 --equal-time 4 --error-scale 1
        # The diagnosis and every method side by side need the Mitsuba references
        glass=$refs/cornell-glass-128x128
        if [ -f "$glass/reference.exr" ]; then
            diag=(--scene scenes/cornell-glass --mutations-per-pixel 256 --direct-spp 0
                --chains 1024 --bootstrap 100000 --mitsuba-reference "$glass" --error-scale 0.5)
            run ch05_mlt ch05/diagnosis_glass "${diag[@]}"
            run ch05_mlt ch05/diagnosis_glass_large_step "${diag[@]}" --large-step 0.1
            # Every method, path space and primary sample space, three seeds per budget
            for scene in cornell-glass door-ajar cornell-box; do
                args=()
                [ $scene = cornell-box ] || args=(--scene scenes/$scene)
                run ch05_mlt ch05/methods_$scene "${args[@]}" --compare --repeats 3 \
                    --mitsuba-reference "$refs/$scene-128x128" --max-seconds 8 --equal-time 4 \
                    --ablation-mpp 0 --pss-ablation-mpp 0
            done
        else
            echo "no Mitsuba reference in $glass: the diagnosis figures are not remade" >&2
        fi
        # The statistics of the tests that chapter 5b's tables quote
        bash tools/test_stats.sh
        ;;
    *)
        echo "unknown chapter '$ch' (expected ch01 to ch05)" >&2
        exit 2
        ;;
    esac
    prune "$ch"
done
