#!/usr/bin/env bash
# Mutation testing of the core files (cargo-mutants): each file is mutated line by line and
# run against the tests that guard it; a mutant that no test catches is a line no test can
# see. Optional and slow (about an hour on 2 cores for all files), never part of CI.
#
#   cargo install cargo-mutants
#   tools/mutants.sh                          # every core file below
#   tools/mutants.sh src/mcmc/chain.rs        # one file
#
# Results go to target/mutants/<file>/mutants.out (missed.txt lists the survivors).
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v cargo-mutants >/dev/null; then
    echo "cargo-mutants is not installed: cargo install cargo-mutants" >&2
    exit 2
fi

# Each core file and the test targets that guard it: the library's unit tests and the
# integration tests (one program, tests/suite, whose test names cannot be filtered by file
# here without also filtering the library's, so all of it runs).
declare -A TESTS=(
    [src/mcmc/chain.rs]="--lib --test=suite"
    [src/mcmc/recording.rs]="--lib --test=suite"
    [src/exponential.rs]="--lib --test=suite"
    [src/mlt/path_space.rs]="--lib --test=suite"
    [src/mlt/mutations/bidirectional.rs]="--lib --test=suite"
    [src/render/integrators/roulette.rs]="--lib --test=suite"
    [src/render/integrators/image_render.rs]="--lib --test=suite"
)

if [ $# -gt 0 ]; then
    files=("$@")
else
    mapfile -t files < <(printf '%s\n' "${!TESTS[@]}" | sort)
fi

for f in "${files[@]}"; do
    if [ -z "${TESTS[$f]:-}" ]; then
        echo "no test selection for $f (add it to TESTS in $0)" >&2
        exit 2
    fi
    args=()
    for t in ${TESTS[$f]}; do
        args+=(-C "$t")
    done
    out="target/mutants/$(echo "$f" | tr / _)"
    mkdir -p "$out"
    echo "== $f (${TESTS[$f]})"
    # Low priority: the machine is shared. A surviving mutant is not a failure of the script.
    # Incremental builds of the optimised test profile can fail to link a mutant ("undefined
    # hidden symbol"), which cargo-mutants would count as unviable: build each mutant whole.
    CARGO_INCREMENTAL=0 nice -n 19 cargo mutants --no-shuffle -j 1 -f "$f" -o "$out" "${args[@]}" || true
done

echo "== survivors"
for f in "${files[@]}"; do
    missed="target/mutants/$(echo "$f" | tr / _)/mutants.out/missed.txt"
    if [ -f "$missed" ]; then
        echo "$f: $(wc -l < "$missed") missed"
        sed 's/^/  /' "$missed"
    fi
done
