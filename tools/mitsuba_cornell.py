"""Render the Cornell box of ../shared/scenes/cornell-box.md with Mitsuba 3 (scalar RGB),
timed, so that `cargo bench --bench render` can set our path tracer beside it in one run.

Optional and never run by CI: it needs `pip install mitsuba` (3.x). The render benchmark
calls it when MITSUBA_PYTHON names a Python that has it (see benches/render.rs):

    python3 tools/mitsuba_cornell.py OUT_DIR SIDE SPP[,SPP...] SEED[,SEED...] REF_SPP

It writes, as linear-RGB EXR files in OUT_DIR:

- `box-spp<N>-seed<S>.exr` for each budget N and seed S: mitsuba.cornell_box() with our comparison
  conventions, a one-pixel box filter and unbounded depth (Russian roulette, Mitsuba's
  own policy: from depth 5, survival min(max throughput, 0.95));
- `default-spp64-seed<S>.exr`: the scene as it ships (path tracer with max_depth 8, Gaussian
  reconstruction filter), and `default-ref-a.exr`, `default-ref-b.exr`: two halves of
  REF_SPP samples of the same with seeds no other render uses, Mitsuba's own converged
  reference for that setting;

and `times.json`: the seconds of each of those renders but the references, mi.render
alone (the scene is loaded, and the thread pool started by a 1-spp render, before any
timing).
"""

import json
import sys
import time

import mitsuba as mi

mi.set_variant("scalar_rgb")


def scene(side, setting):
    d = mi.cornell_box()
    d["sensor"]["film"]["width"] = side
    d["sensor"]["film"]["height"] = side
    if setting == "box":
        d["sensor"]["film"]["rfilter"] = {"type": "box"}
        d["integrator"]["max_depth"] = -1
    s = mi.load_dict(d)
    mi.render(s, spp=1)
    return s


def save(image, path):
    # Synchronously: mi.util.write_bitmap writes on a background thread by default, and
    # renders timed while such a write is pending ran twice as slow here.
    mi.Bitmap(image).write(path)


def timed(s, spp, seed):
    start = time.perf_counter()
    image = mi.render(s, spp=spp, seed=seed)
    return image, time.perf_counter() - start


def main():
    out, side = sys.argv[1], int(sys.argv[2])
    budgets = [int(s) for s in sys.argv[3].split(",")]
    seeds = [int(s) for s in sys.argv[4].split(",")]
    ref_spp = int(sys.argv[5])
    times = {}
    box = scene(side, "box")
    for spp in budgets:
        for seed in seeds:
            name = f"box-spp{spp}-seed{seed}"
            image, times[name] = timed(box, spp, seed)
            save(image, f"{out}/{name}.exr")
    default = scene(side, "default")
    for seed in seeds:
        name = f"default-spp64-seed{seed}"
        image, times[name] = timed(default, 64, seed)
        save(image, f"{out}/{name}.exr")
    for half, seed in (("a", 1001), ("b", 1002)):
        image = mi.render(default, spp=ref_spp // 2, seed=seed)
        save(image, f"{out}/default-ref-{half}.exr")
    with open(f"{out}/times.json", "w") as f:
        json.dump(times, f, indent=1)


if __name__ == "__main__":
    main()
