#!/usr/bin/env bash
# Instructions per sample of chapter 3's renders, counted by callgrind: deterministic where
# timings on a shared machine wander. For each render at 16 samples per pixel (stratified,
# Metropolis, Metropolis of a constant image: the chain alone) it counts the render, then
# the render's own radiance calls replayed alone, and prints the render's overhead over its
# ray tracing; last, the chain written by hand (benches/tracer.rs), per step.
#
#     bash tools/instructions.sh        (needs valgrind; about two minutes)
#     INSTRUCTIONS_SUMMARY=book/pages/figures/speed/instructions.json bash tools/instructions.sh
#         also writes the counts there as JSON (the date, and per render its samples,
#         radiance calls and instructions, of the render and of its replay), which the
#         book quotes
#     bash tools/instructions.sh --cache
#         also simulates the caches and branch predictor (slower): first-level cache misses
#         and mispredicted branches per sample, for the Metropolis render and its replay
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v valgrind >/dev/null; then
    echo "tools/instructions.sh needs valgrind (e.g. apt install valgrind)" >&2
    exit 2
fi
exe=$(cargo bench --bench tracer --no-run --message-format=json 2>/dev/null |
    grep '"name":"tracer"' | grep -o '"executable":"[^"]*"' | tail -1 | cut -d'"' -f4)
if [ -z "$exe" ]; then
    echo "could not build the tracer bench (cargo bench --bench tracer --no-run)" >&2
    exit 2
fi
# The instructions collected inside function $2 while the binary runs render $1
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
        --toggle-collect="tracer::$2" "$exe" --instructions "$1" 2>&1 |
        sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
# The simulated first-level data-cache misses and mispredicted branches inside function $2
# while the binary runs render $1 (callgrind's event order: Ir Dr Dw I1mr D1mr D1mw ILmr
# DLmr DLmw Bc Bcm Bi Bim)
misses() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
        --cache-sim=yes --branch-sim=yes \
        --toggle-collect="tracer::$2" "$exe" --instructions "$1" 2>&1 |
        sed -n 's/.*Collected : //p' | awk '{print $5 + $6, $11 + $13}'
}
# The binary's own count of samples and calls for render $1
sizes() { "$exe" --instructions "$1"; }
echo "instructions per sample (callgrind), 320 x 240 default scene, one thread:"
rows=()
for what in stratified metropolis flat hand; do
    read -r _ samples _ calls < <(sizes "$what")
    render=$(count "$what" render_once)
    replay=$(count "$what" replay_once)
    rows+=("$what $samples $calls $render ${replay:-0}")
    awk -v w="$what" -v s="$samples" -v c="$calls" -v r="$render" -v p="$replay" 'BEGIN {
        if (c > 0)
            printf "  %-10s render %6.0f, its %d radiance calls alone %6.0f (%.0f per call): overhead %.1f%%\n",
                w, r / s, c, p / s, p / c, 100 * (r / p - 1)
        else
            printf "  %-10s render %6.0f (the constant image: no ray tracing)\n", w, r / s
    }'
done
if [ "${1:-}" = --cache ]; then
    read -r _ samples _ calls < <(sizes metropolis)
    read -r d1r br < <(misses metropolis render_once)
    read -r d1p bp < <(misses metropolis replay_once)
    cache="$samples $d1r $br $d1p $bp"
    awk -v s="$samples" -v a="$d1r" -v b="$br" -v c="$d1p" -v d="$bp" 'BEGIN {
        printf "simulated, per sample of the Metropolis render: D1 misses %.2f (its replay %.2f), mispredicted branches %.2f (its replay %.2f)\n",
            a / s, c / s, b / s, d / s
    }'
fi
if [ -n "${INSTRUCTIONS_SUMMARY:-}" ]; then
    python3 - "$INSTRUCTIONS_SUMMARY" "${cache:-}" "${rows[@]}" <<'PY'
import datetime, json, os, sys
rows = []
for row in sys.argv[3:]:
    what, samples, calls, render, replay = row.split()
    samples, calls, render, replay = int(samples), int(calls), int(render), int(replay)
    r = {"render": what, "samples": samples, "radiance_calls": calls,
         "instructions": render, "per_sample": render / samples}
    if calls > 0:
        r.update({"replay_instructions": replay, "replay_per_sample": replay / samples,
                  "replay_per_call": replay / calls, "overhead": render / replay - 1,
                  "beyond_replay_per_sample": (render - replay) / samples})
    rows.append(r)
summary = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"),
           "width": 320, "height": 240, "renders": rows}
if sys.argv[2]:
    # The Metropolis render's simulated first-level data-cache misses and mispredicted
    # branches per sample, and its replay's
    s, d1r, br, d1p, bp = map(int, sys.argv[2].split())
    summary["cache"] = {"d1_misses_per_sample": d1r / s, "replay_d1_misses_per_sample": d1p / s,
                        "mispredicted_per_sample": br / s, "replay_mispredicted_per_sample": bp / s}
path = sys.argv[1]
with open(path + ".part", "w") as f:
    json.dump(summary, f, indent=1)
    f.write("\n")
os.replace(path + ".part", path)
print(f"summary written to {path}")
PY
fi
