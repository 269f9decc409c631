#!/usr/bin/env bash
# Runs the tests whose statistics chapter 5b quotes (the bidirectional mutation's and the
# large step's stationarity and density tests, right and deliberately wrong) with
# METROPOLIS_TEST_STATS set, so that each writes what it measured as a JSON table
# (tests/suite/common/stats_table.rs); the book quotes the tables in book/pages/figures/ch05/tests/
# with {{#value}}. The tests use fixed seeds: the tables change only when the code does.
#
# Complete or nothing: the tests write into a fresh folder beside the tables, and only when
# every test passed and every table a page quotes is there does that folder replace the old
# one. A failing or interrupted run leaves the old tables as they were, never a mix.
#
#     bash tools/test_stats.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out=book/pages/figures/ch05/tests
mkdir -p "$(dirname "$out")"
new=$(mktemp -d "$out.new.XXXXXX")
old=$out.old.$$
trap 'rm -rf -- "$new" "$old"' EXIT
chmod 755 "$new"
if ! METROPOLIS_TEST_STATS="$PWD/$new" \
    cargo test --quiet --release --test suite -- bidirectional:: large_step::; then
    echo "test_stats.sh: a test failed; the tables in $out are unchanged" >&2
    exit 1
fi
missing=()
for table in $(grep -oh "${out#book/pages/}/[A-Za-z0-9_.-]*\.json" book/pages/*.md | sort -u); do
    [ -f "$new/${table##*/}" ] || missing+=("$table")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "test_stats.sh: no test wrote ${missing[*]}; the tables in $out are unchanged" >&2
    exit 1
fi
[ ! -d "$out" ] || mv -- "$out" "$old"
mv -- "$new" "$out"
