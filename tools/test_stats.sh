#!/usr/bin/env bash
# Runs the tests whose statistics chapter 5b quotes (the bidirectional mutation's and the
# large step's stationarity and density tests, right and deliberately wrong) with
# METROPOLIS_TEST_STATS set, so that each writes what it measured as a JSON table into
# book/pages/figures/ch05/tests/ (tests/common/stats_table.rs); the book quotes the tables
# with {{#value}}. The tests use fixed seeds: the tables change only when the code does.
#
#     bash tools/test_stats.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out=book/pages/figures/ch05/tests
mkdir -p "$out"
METROPOLIS_TEST_STATS="$PWD/$out" \
    cargo test --quiet --release --test bidirectional --test large_step
