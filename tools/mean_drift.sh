#!/usr/bin/env bash
# Does a Markov chain integrator drift in brightness? Renders each scene of chapter 5 with
# MLT, PSSMLT and MMLT at many mutations per pixel on a small image (one seed) and compares
# the image's mean luminance with the independent reference's (tools/mitsuba_reference.py,
# whose mean does not depend on the image size), beside the relative standard error of the
# bootstrap's b, which scales the whole image. Writes OUT/drift.json and prints the table.
#
#     bash tools/mean_drift.sh OUT REFERENCES [MUTATIONS_PER_PIXEL] [SIZE]
#
# REFERENCES holds one folder per scene, SCENE-128x128; MUTATIONS_PER_PIXEL defaults to
# 1024, SIZE (width and height) to 32. CH05_MLT=PATH measures that binary instead of
# building target/release/ch05_mlt.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?output folder}
refs=${2:?folder of the references}
mpp=${3:-1024}
size=${4:-32}
bin=${CH05_MLT:-}
if [ -z "$bin" ]; then
    cargo build --quiet --release --bin ch05_mlt
    bin=target/release/ch05_mlt
fi
for scene in cornell-glass door-ajar cornell-box; do
    args=()
    [ $scene = cornell-box ] || args=(--scene scenes/$scene)
    for integrator in mlt pssmlt mmlt; do
        "$bin" --quiet "${args[@]}" --integrator $integrator \
            --mutations-per-pixel "$mpp" --width "$size" --height "$size" \
            --out "$out/$scene/$integrator" >/dev/null
        echo "$scene $integrator done" >&2
    done
done
python3 - "$out" "$refs" "$mpp" "$size" <<'PY'
import json, sys
out, refs, mpp, size = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
lum = lambda c: 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
rows = []
for scene in ["cornell-glass", "door-ajar", "cornell-box"]:
    ref = json.load(open(f"{refs}/{scene}-128x128/reference.json"))
    for integrator in ["mlt", "pssmlt", "mmlt"]:
        s = json.load(open(f"{out}/{scene}/{integrator}/summary.json"))
        rows.append({
            "scene": scene,
            "integrator": integrator,
            "mean_vs_reference": lum(s["mean_radiance"]) / lum(ref["mean"]) - 1,
            "b_relative_std_error": s["b_std_error"] / s["b"],
            "bootstrap": s["bootstrap"],
            "seconds": s["seconds"],
        })
summary = {"mutations_per_pixel": mpp, "width": size, "height": size, "seeds": 1, "runs": rows}
json.dump(summary, open(f"{out}/drift.json", "w"), indent=1)
for r in rows:
    print(f"{r['scene']:14} {r['integrator']:7} mean {100 * r['mean_vs_reference']:+.2f}%, "
          f"b std error {100 * r['b_relative_std_error']:.2f}%, {r['seconds']:.1f} s")
PY
