#!/usr/bin/env python3
"""Where two settings of a tools/sweep.sh run differ in error: their squared error against
the reference split by the reference's luminance, at equal CPU time.

    python3 tools/error_by_luminance.py REFERENCE_DIR SWEEP_OUT/LABEL_A SWEEP_OUT/LABEL_B [SEEDS]

Each setting's squared error is the mean over its seeds (1..SEEDS, default 3) of every
pixel's squared error (the mean over the three channels), less the reference's own
(estimated from the variance of its pass-<i>.exr), over the pixels that ch05_mlt's RMSE
keeps (not the image's 2-pixel border, not within 2 pixels of a pixel of luminance 3 or
more). Multiplied by each setting's mean CPU seconds (the sweep's cpu_seconds files), the
ratio A / B per class is their efficiency ratio there: above 1, A is worse at equal time.
Prints per class of reference luminance: the pixels, that ratio, the class's share of A's
error and of A's excess over B; then the share of each setting's error in its worst 1% and
5% of pixels. Needs numpy and Mitsuba 3 (to read the EXR files).
"""
import glob
import sys

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")


def load(path):
    """The RGB channels of an EXR image, as float64."""
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def luminance(c):
    return 0.2126 * c[..., 0] + 0.7152 * c[..., 1] + 0.0722 * c[..., 2]


def kept(lum):
    """The pixels ch05_mlt's RMSE keeps (src/app/experiments/ch05_compare.rs)."""
    mask = np.ones(lum.shape, bool)
    mask[:2, :] = mask[-2:, :] = mask[:, :2] = mask[:, -2:] = False
    for y, x in zip(*np.nonzero(lum >= 3.0)):
        mask[max(0, y - 2):y + 3, max(0, x - 2):x + 3] = False
    return mask


def squared_error_x_cpu(setting, reference, own, mask, seeds):
    """Per pixel: the mean squared error over the seeds less the reference's own, times the
    mean CPU seconds; and those seconds."""
    se = np.mean([((load(f"{setting}/{s}/image.exr") - reference) ** 2).mean(axis=2)
                  for s in range(1, seeds + 1)], axis=0)
    cpu = np.mean([sum(map(float, open(f"{setting}/{s}/cpu_seconds").read().split()))
                   for s in range(1, seeds + 1)])
    return np.where(mask, se - own, 0.0) * cpu, cpu


def main():
    if len(sys.argv) not in (4, 5):
        sys.exit(__doc__)
    ref_dir, a, b = sys.argv[1:4]
    seeds = int(sys.argv[4]) if len(sys.argv) == 5 else 3
    reference = load(f"{ref_dir}/reference.exr")
    passes = [load(p) for p in sorted(glob.glob(f"{ref_dir}/pass-*.exr"))]
    own = (np.var(passes, axis=0, ddof=1) / len(passes)).mean(axis=2) if len(passes) > 1 else 0.0
    lum = luminance(reference)
    mask = kept(lum)
    ea, cpu_a = squared_error_x_cpu(a, reference, own, mask, seeds)
    eb, cpu_b = squared_error_x_cpu(b, reference, own, mask, seeds)
    n = mask.sum()
    print(f"A = {a}: MSE {ea.sum() / n / cpu_a:.3e} at {cpu_a:.2f} CPU s")
    print(f"B = {b}: MSE {eb.sum() / n / cpu_b:.3e} at {cpu_b:.2f} CPU s")
    print(f"(reference's own MSE {np.mean(np.where(mask, own, 0.0)) * lum.size / n:.2e}, "
          f"subtracted; {n} pixels kept)")
    print(f"MSE x CPU, A / B: {ea.sum() / eb.sum():.3f}")
    excess = ea - eb
    print(f"{'luminance':>13} {'pixels':>7} {'A/B':>6} {'of A':>7} {'of excess':>10}")
    edges = [0.0, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, np.inf]
    for lo, hi in zip(edges, edges[1:]):
        m = (lum >= lo) & (lum < hi) & mask
        if m.any():
            print(f"{lo:>6}-{hi:<6} {m.sum():7d} {ea[m].sum() / eb[m].sum():6.2f} "
                  f"{ea[m].sum() / ea.sum():7.1%} {excess[m].sum() / excess.sum():10.1%}")
    for q in (0.01, 0.05):
        k = max(1, int(q * n))
        worst = lambda e: np.sort(e[mask])[-k:].sum() / e.sum()
        print(f"worst {q:.0%} of pixels hold: A {worst(ea):.1%}, B {worst(eb):.1%}")


if __name__ == "__main__":
    main()
