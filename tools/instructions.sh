#!/usr/bin/env bash
# Instructions counted by callgrind: deterministic where timings on a shared machine wander.
#
# Chapter 3's renders: for each render at 16 samples per pixel (stratified, Metropolis,
# Metropolis of a constant image: the chain alone) it counts the render, then the render's
# own radiance calls replayed alone, and prints the render's overhead over its ray tracing;
# last, the chain written by hand (benches/tracer.rs), per step.
#
# Chapter 5's renders (64 x 64, one thread): the path tracer on the three scenes, BDPT and
# MLT on the Cornell box, each the whole run, its closest-hit and shadow-ray queries and
# their triangle tests (tools/callgrind_queries.py), and its rays.
#
#     bash tools/instructions.sh        (needs valgrind; about four minutes)
#     INSTRUCTIONS_SUMMARY=book/pages/figures/speed/instructions.json bash tools/instructions.sh
#         also writes the counts there as JSON (the date; per chapter 3 render its samples,
#         radiance calls and instructions, of the render and of its replay; per chapter 5
#         render its command line, rays and counts), which the book quotes
#     bash tools/instructions.sh --cache
#         also simulates the caches and branch predictor (slower): first-level cache misses
#         and mispredicted branches per sample, for the Metropolis render and its replay
#     bash tools/instructions.sh --only ch03|ch05
#         counts one chapter's renders; the summary keeps the other chapter's counts
set -euo pipefail
cd "$(dirname "$0")/.."
cache=no
only=
while [ $# -gt 0 ]; do
    case $1 in
    --cache) cache=yes; shift ;;
    --only) only=${2:?--only needs ch03 or ch05}; shift 2 ;;
    *) echo "unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
    esac
done
case $only in '' | ch03 | ch05) ;; *) echo "--only takes ch03 or ch05, not '$only'" >&2; exit 2 ;; esac
if ! command -v valgrind >/dev/null; then
    echo "tools/instructions.sh needs valgrind (e.g. apt install valgrind)" >&2
    exit 2
fi
# Chapter 3's counts: "samples calls render replay" per render, and the cache simulation's
ch03() {
    local exe what samples calls render replay d1r br d1p bp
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
    # The simulated first-level data-cache misses and mispredicted branches inside function
    # $2 while the binary runs render $1 (callgrind's event order: Ir Dr Dw I1mr D1mr D1mw
    # ILmr DLmr DLmw Bc Bcm Bi Bim)
    misses() {
        valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
            --cache-sim=yes --branch-sim=yes \
            --toggle-collect="tracer::$2" "$exe" --instructions "$1" 2>&1 |
            sed -n 's/.*Collected : //p' | awk '{print $5 + $6, $11 + $13}'
    }
    # The binary's own count of samples and calls for render $1
    sizes() { "$exe" --instructions "$1"; }
    echo "instructions per sample (callgrind), 320 x 240 default scene, one thread:"
    for what in stratified metropolis flat hand; do
        read -r _ samples _ calls < <(sizes "$what")
        render=$(count "$what" render_once)
        replay=$(count "$what" replay_once)
        echo "$what $samples $calls $render ${replay:-0}" >>"$tmp/ch03"
        awk -v w="$what" -v s="$samples" -v c="$calls" -v r="$render" -v p="$replay" 'BEGIN {
            if (c > 0)
                printf "  %-10s render %6.0f, its %d radiance calls alone %6.0f (%.0f per call): overhead %.1f%%\n",
                    w, r / s, c, p / s, p / c, 100 * (r / p - 1)
            else
                printf "  %-10s render %6.0f (the constant image: no ray tracing)\n", w, r / s
        }'
    done
    if [ $cache = yes ]; then
        read -r _ samples _ calls < <(sizes metropolis)
        read -r d1r br < <(misses metropolis render_once)
        read -r d1p bp < <(misses metropolis replay_once)
        echo "$samples $d1r $br $d1p $bp" >"$tmp/cache"
        awk -v s="$samples" -v a="$d1r" -v b="$br" -v c="$d1p" -v d="$bp" 'BEGIN {
            printf "simulated, per sample of the Metropolis render: D1 misses %.2f (its replay %.2f), mispredicted branches %.2f (its replay %.2f)\n",
                a / s, c / s, b / s, d / s
        }'
    fi
}

# Chapter 5's renders, "NAME|FLAGS", each at 64 x 64 on one thread
ch05_renders=(
    "path cornell-box|--integrator path --spp 16"
    "path cornell-glass|--integrator path --spp 16 --scene scenes/cornell-glass"
    "path door-ajar|--integrator path --spp 16 --scene scenes/door-ajar"
    "bdpt cornell-box|--integrator bdpt --spp 4"
    "mlt cornell-box|--integrator mlt --mutations-per-pixel 16"
)
# Chapter 5's counts: one JSON line per render
ch05() {
    local r name flags counts
    cargo build --quiet --release --bin ch05_mlt
    echo "instructions (callgrind) of chapter 5's renders, 64 x 64, one thread:"
    for r in "${ch05_renders[@]}"; do
        name=${r%%|*}
        flags="${r#*|} --width 64 --height 64"
        rm -rf "$tmp/run"
        # shellcheck disable=SC2086 # the flags are words
        RAYON_NUM_THREADS=1 valgrind --tool=callgrind --demangle=no \
            --callgrind-out-file="$tmp/callgrind.out" target/release/ch05_mlt --quiet \
            $flags --out "$tmp/run" >"$tmp/valgrind.log" 2>&1 ||
            { cat "$tmp/valgrind.log" >&2; exit 1; }
        counts=$(python3 tools/callgrind_queries.py "$tmp/callgrind.out" src/render/geometry/bvh.rs)
        python3 - "$name" "$flags" "$counts" "$tmp/run/summary.json" <<'PY' | tee -a "$tmp/ch05"
import json, sys
name, flags, counts, summary = sys.argv[1:]
integrator, scene = name.split()
row = {"integrator": integrator, "scene": scene, "flags": flags,
       "rays": json.load(open(summary))["rays"], **json.loads(counts)}
for q in ("closest_hit", "shadow"):
    row[q]["per_query"] = row[q]["instructions"] / row[q]["queries"]
row["per_ray"] = row["instructions"] / row["rays"]
# The share of the run spent in the two queries
row["queries_share"] = (row["closest_hit"]["instructions"] + row["shadow"]["instructions"]) / row["instructions"]
print(json.dumps(row))
PY
    done
}

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ "$only" = ch05 ] || ch03
[ "$only" = ch03 ] || ch05
if [ -n "${INSTRUCTIONS_SUMMARY:-}" ]; then
    python3 - "$INSTRUCTIONS_SUMMARY" "$tmp" "$only" <<'PY'
import datetime, json, os, sys
path, tmp, only = sys.argv[1:]
today = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
# With --only, the other chapter's counts stay as they were
summary = {}
if only and os.path.exists(path):
    summary = json.load(open(path))
if only != "ch05":
    for key in ("date", "width", "height", "renders", "cache"):
        summary.pop(key, None)
    rows = []
    for row in open(os.path.join(tmp, "ch03")):
        what, samples, calls, render, replay = row.split()
        samples, calls, render, replay = int(samples), int(calls), int(render), int(replay)
        r = {"render": what, "samples": samples, "radiance_calls": calls,
             "instructions": render, "per_sample": render / samples}
        if calls > 0:
            r.update({"replay_instructions": replay, "replay_per_sample": replay / samples,
                      "replay_per_call": replay / calls, "overhead": render / replay - 1,
                      "beyond_replay_per_sample": (render - replay) / samples})
        rows.append(r)
    summary.update({"date": today, "width": 320, "height": 240, "renders": rows})
    if os.path.exists(os.path.join(tmp, "cache")):
        # The Metropolis render's simulated first-level data-cache misses and mispredicted
        # branches per sample, and its replay's
        s, d1r, br, d1p, bp = map(int, open(os.path.join(tmp, "cache")).read().split())
        summary["cache"] = {"d1_misses_per_sample": d1r / s,
                            "replay_d1_misses_per_sample": d1p / s,
                            "mispredicted_per_sample": br / s,
                            "replay_mispredicted_per_sample": bp / s}
if only != "ch03":
    rows = [json.loads(line) for line in open(os.path.join(tmp, "ch05"))]
    summary["ch05"] = {"date": today, "width": 64, "height": 64, "renders": rows}
with open(path + ".part", "w") as f:
    json.dump(summary, f, indent=1)
    f.write("\n")
os.replace(path + ".part", path)
print(f"summary written to {path}")
PY
fi
