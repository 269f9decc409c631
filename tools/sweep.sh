#!/usr/bin/env bash
# Renders chapter 5's scene once per setting and seed and measures each render against an
# independent reference (tools/mitsuba_reference.py). The settings are interleaved within
# each seed, so that a change of the machine's load falls on all of them. Prints, per
# setting: the RMSE (root of the mean squared error over the seeds) and its range, the mean
# time, the efficiency 1 / (MSE x time) relative to the first setting's (above 1: better),
# the effective sample size of the statistic "the path lands in the top half" (mutations
# divided by the mean integrated autocorrelation time of the diagnosed chains; "?" where
# a chain was too short for its estimate to be reliable), and the image's mean luminance
# relative to the reference's, and the mean CPU seconds (user and system, of the whole run)
# with the efficiency by them: on a machine shared with other work the CPU time grows less
# than the wall-clock time. Writes the table as OUT/sweep.json, each row with what made it:
# the setting's flags, the scene, the seeds (1 to SEEDS), the threads (RAYON_NUM_THREADS)
# and the commit the binary was built from.
#
#     bash tools/sweep.sh OUT REFERENCE_DIR SCENE SEEDS 'LABEL|FLAGS' ['LABEL|FLAGS' ...]
#
# SCENE is a scene folder or "" for the embedded Cornell box; FLAGS are ch05_mlt's flags
# (the integrator, the budget, the setting measured). CH05_MLT=PATH measures that binary
# (one built from another commit, say) instead of building target/release/ch05_mlt, and
# CH05_MLT_COMMIT names the commit it was built from (else "unknown"); RAYON_NUM_THREADS=1
# renders on one thread, so that CPU seconds and wall-clock agree.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?output folder}
reference=${2:?reference folder}
scene=${3?scene folder or ""}
seeds=${4:?number of seeds}
shift 4
[ $# -gt 0 ] || { echo "no settings given" >&2; exit 2; }
for s in "$@"; do
    [[ $s == *"|"* ]] || { echo "setting '$s' is not LABEL|FLAGS" >&2; exit 2; }
done
scene_args=()
[ -n "$scene" ] && scene_args=(--scene "$scene")
bin=${CH05_MLT:-}
commit=${CH05_MLT_COMMIT:-unknown}
if [ -z "$bin" ]; then
    cargo build --quiet --release --bin ch05_mlt
    bin=target/release/ch05_mlt
    # The commit built, marked when the sources differ from it
    commit=$(git rev-parse --short HEAD)
    git diff --quiet HEAD -- src Cargo.toml Cargo.lock || commit=$commit-modified
fi
for seed in $(seq 1 "$seeds"); do
    for s in "$@"; do
        label=${s%%|*}
        read -r -a flags <<<"${s#*|}"
        dir=$out/$label/$seed
        mkdir -p "$dir"
        /usr/bin/time -f '%U %S' -o "$dir/cpu_seconds" "$bin" --quiet "${scene_args[@]}" --seed "$seed" \
            --mitsuba-reference "$reference" "${flags[@]}" --out "$dir" >/dev/null
        echo "$label seed $seed: $(grep -o '"rmse": [0-9.e-]*' "$dir/summary.json" | head -1)" >&2
    done
done
python3 - "$out" "$reference" "$seeds" "$scene" "$commit" "${RAYON_NUM_THREADS:-}" "$@" <<'EOF'
import json, math, sys
out, reference, seeds = sys.argv[1], sys.argv[2], int(sys.argv[3])
scene, commit, threads = sys.argv[4], sys.argv[5], sys.argv[6]
settings = [s.split("|", 1) for s in sys.argv[7:]]
lum = lambda c: 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
ref_mean = lum(json.load(open(f"{reference}/reference.json"))["mean"])
rows = []
for label, flags in settings:
    runs = [json.load(open(f"{out}/{label}/{s}/summary.json")) for s in range(1, seeds + 1)]
    mse = sum(r["rmse"] ** 2 for r in runs) / len(runs)
    t = sum(r["seconds"] for r in runs) / len(runs)
    cpu = sum(sum(map(float, open(f"{out}/{label}/{s}/cpu_seconds").read().split()))
              for s in range(1, seeds + 1)) / seeds
    taus = [d for r in runs for d in r.get("diagnostics", []) if d]
    ess = None
    if taus:
        tau = sum(d["tau"] for d in taus) / len(taus)
        ess = sum(r["mutations"] for r in runs) / len(runs) / tau
    rows.append({
        "setting": label,
        "rmse": math.sqrt(mse),
        "rmse_range": [min(r["rmse"] for r in runs), max(r["rmse"] for r in runs)],
        "seconds": t,
        "mse_x_seconds": mse * t,
        "cpu_seconds": cpu,
        "mse_x_cpu_seconds": mse * cpu,
        "ess": ess,
        "ess_reliable": all(d["reliable"] for d in taus) if taus else None,
        "stuck_chains": sum(r.get("stuck_chains", 0) for r in runs) / len(runs),
        "mean_vs_reference": sum(lum(r["mean_radiance"]) for r in runs) / len(runs) / ref_mean - 1,
        "seeds": seeds,
        "flags": " ".join(flags.split()),
        "scene": scene or None,
        "threads": int(threads) if threads else None,
        "commit": commit,
    })
base, base_cpu = rows[0]["mse_x_seconds"], rows[0]["mse_x_cpu_seconds"]
for r in rows:
    r["efficiency"] = base / r["mse_x_seconds"]
    r["efficiency_cpu"] = base_cpu / r["mse_x_cpu_seconds"]
json.dump(rows, open(f"{out}/sweep.json", "w"), indent=1)
print(f"{'setting':<22} {'RMSE':>8} {'range':>17} {'seconds':>8} {'efficiency':>10} "
      f"{'CPU s':>7} {'by CPU':>6} {'ESS':>9} {'mean':>7}")
for r in rows:
    ess = "-" if r["ess"] is None else f"{r['ess']:.0f}" + ("" if r["ess_reliable"] else "?")
    lo, hi = r["rmse_range"]
    print(f"{r['setting']:<22} {r['rmse']:8.5f} {lo:8.5f}-{hi:8.5f} {r['seconds']:8.2f} "
          f"{r['efficiency']:10.2f} {r['cpu_seconds']:7.2f} {r['efficiency_cpu']:6.2f} {ess:>9} "
          f"{100 * r['mean_vs_reference']:+6.2f}%")
EOF
