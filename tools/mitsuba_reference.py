"""Render an independent Mitsuba 3 reference of one of the project's scenes, so that
`ch05_mlt --compare --mitsuba-reference DIR` can measure every method against a renderer
that shares no code with ours.

Optional and never run by CI: it needs `pip install mitsuba` (3.x); for speed, the LLVM
variant (`apt-get install libllvm19`; the script finds libLLVM-19.so itself, or takes
DRJIT_LIBLLVM_PATH). Usage:

    python3 tools/mitsuba_reference.py SCENE OUT_DIR [--spp 65536] [--passes 16]
                                         [--width W] [--height H] [--variant llvm_ad_rgb]

SCENE is a folder holding scene.json (scenes/cornell-glass) or a scene.json itself;
`embedded` (or scenes/cornell-box) is the library's Cornell box. It writes to OUT_DIR:

- `pass-<i>.exr`: pass i, `spp / passes` samples per pixel with seed i;
- `reference.exr`: the mean of the passes (linear RGB, 32-bit float);
- `reference.json`: the settings, the per-pass and total seconds, the mean of each
  channel, and the standard error of each channel's mean from the spread of the passes.

The conventions (those of the project's comparisons): a pinhole with the scene's field of
view along the smaller image axis, a one-pixel box filter, the `path` integrator with
unbounded depth (`max_depth = -1`, Russian roulette), flat facets (`face_normals`),
Lambertian `diffuse` surfaces with reflectance Kd, a `conductor` with a perfect mirror for
illum 3/5/8, a `dielectric` with `int_ior` = Ni and `ext_ior` = 1 for glass, and one-sided
`area` emitters of radiance Ke on the side the triangles' winding normal points to.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


def find_libllvm():
    if "DRJIT_LIBLLVM_PATH" in os.environ:
        return
    for p in (
        "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
        "/usr/lib/llvm-19/lib/libLLVM-19.so",
        "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1",
    ):
        if os.path.exists(p):
            os.environ["DRJIT_LIBLLVM_PATH"] = p
            return


def parse_mtl(path):
    """Materials by name: kd, ke, ni, illum, transparency, as the project's loader reads them."""
    mats, cur = {}, None
    for line in open(path):
        t = line.split()
        if not t or t[0].startswith("#"):
            continue
        if t[0] == "newmtl":
            cur = mats.setdefault(
                t[1], {"kd": [0.8] * 3, "ks": [1.0] * 3, "ke": [0.0] * 3, "ni": 1.5,
                       "illum": 1, "transparent": False})
        elif cur is None:
            continue
        elif t[0] in ("Kd", "Ks", "Ke"):
            v = [float(x) for x in t[1:4]]
            cur[t[0].lower()] = v if len(v) == 3 else v * 3
        elif t[0] == "Ni":
            cur["ni"] = float(t[1])
        elif t[0] == "illum":
            cur["illum"] = int(t[1])
        elif t[0] == "d" and float(t[1]) < 1.0:
            cur["transparent"] = True
        elif t[0] == "Tr" and float(t[1]) > 0.0:
            cur["transparent"] = True
        elif t[0] == "Tf" and any(float(x) > 0.0 for x in t[1:4]):
            cur["transparent"] = True
    return mats


def parse_obj(path):
    """Triangles (fan-cut polygons) grouped by material, and the MTL files named."""
    verts, groups, mtllibs, cur = [], {}, [], None
    for line in open(path):
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            verts.append([float(x) for x in t[1:4]])
        elif t[0] == "mtllib":
            mtllibs.append(" ".join(t[1:]))
        elif t[0] == "usemtl":
            cur = t[1]
        elif t[0] == "f":
            idx = []
            for tok in t[1:]:
                i = int(tok.split("/")[0])
                idx.append(i - 1 if i > 0 else len(verts) + i)
            for j in range(1, len(idx) - 1):
                groups.setdefault(cur, []).append((idx[0], idx[j], idx[j + 1]))
    return np.array(verts, dtype=np.float64), groups, mtllibs


def bsdf_of(m):
    illum = m["illum"]
    glass = illum in (4, 6, 7, 9) or (illum in (0, 1, 2) and m["transparent"] and m["ni"] > 1)
    if glass:
        return {"type": "dielectric", "int_ior": m["ni"], "ext_ior": 1.0}
    if illum in (3, 5, 8):
        return {"type": "conductor", "material": "none",
                "specular_reflectance": {"type": "rgb", "value": m["ks"]}}
    return {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["kd"]}}


def load_description(scene):
    if scene in ("embedded", "cornell-box"):
        scene = os.path.join(REPO, "scenes", "cornell-box")
    path = os.path.join(scene, "scene.json") if os.path.isdir(scene) else scene
    desc = json.load(open(path))
    return desc, os.path.dirname(os.path.abspath(path))


def build(mi, desc, base, width, height, mesh_dir):
    verts, groups, mtllibs = parse_obj(os.path.join(base, desc["obj"]))
    mats = {}
    for lib in mtllibs:
        mats.update(parse_mtl(os.path.join(base, lib)))
    cam = desc["camera"]
    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": -1},
        "sensor": {
            "type": "perspective",
            "fov": cam["fov_degrees"],
            "fov_axis": "smaller",
            "near_clip": 1e-4,
            "to_world": mi.ScalarTransform4f().look_at(
                origin=cam["origin"], target=cam["look_at"], up=cam["up"]),
            "film": {"type": "hdrfilm", "width": width, "height": height,
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent"},
        },
    }
    os.makedirs(mesh_dir, exist_ok=True)
    for i, (name, tris) in enumerate(sorted(groups.items(), key=lambda g: str(g[0]))):
        m = mats.get(name, {"kd": [0.8] * 3, "ke": [0.0] * 3, "illum": 1, "ni": 1.5,
                            "transparent": False, "ks": [1.0] * 3})
        # One OBJ per material, unshared vertices so that every triangle is flat.
        obj = os.path.join(mesh_dir, f"shape-{i}.obj")
        with open(obj, "w") as f:
            for a, b, c in tris:
                for v in (a, b, c):
                    f.write("v %.17g %.17g %.17g\n" % tuple(verts[v]))
            for j in range(len(tris)):
                f.write(f"f {3 * j + 1} {3 * j + 2} {3 * j + 3}\n")
        shape = {"type": "obj", "filename": obj, "face_normals": True, "bsdf": bsdf_of(m)}
        if any(x > 0 for x in m["ke"]):
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": m["ke"]}}
        scene[f"shape-{i}"] = shape
    return scene


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("--spp", type=int, default=65536)
    ap.add_argument("--passes", type=int, default=16)
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    a = ap.parse_args()
    find_libllvm()
    import mitsuba as mi

    mi.set_variant(a.variant)
    desc, base = load_description(a.scene)
    w = a.width or desc.get("resolution", [128, 128])[0]
    h = a.height or desc.get("resolution", [128, 128])[1]
    os.makedirs(a.out, exist_ok=True)
    scene = mi.load_dict(build(mi, desc, base, w, h, os.path.join(a.out, "meshes")))
    per_pass = max(1, a.spp // a.passes)
    mi.render(scene, spp=4, seed=10_000)  # warm-up: compiles the kernels
    images, seconds = [], []
    for i in range(a.passes):
        start = time.perf_counter()
        img = np.array(mi.render(scene, spp=per_pass, seed=i), dtype=np.float64)
        seconds.append(time.perf_counter() - start)
        mi.Bitmap(img.astype(np.float32)).write(os.path.join(a.out, f"pass-{i}.exr"))
        images.append(img[..., :3])
        print(f"pass {i + 1}/{a.passes}: {per_pass} spp in {seconds[-1]:.1f} s", file=sys.stderr)
    ref = np.mean(images, axis=0)
    tmp = os.path.join(a.out, "reference.tmp.exr")
    mi.Bitmap(ref.astype(np.float32)).write(tmp)
    os.replace(tmp, os.path.join(a.out, "reference.exr"))
    means = np.array([im.reshape(-1, 3).mean(axis=0) for im in images])
    info = {
        "renderer": f"mitsuba {mi.__version__} {a.variant}",
        "scene": a.scene, "width": w, "height": h,
        "spp": per_pass * a.passes, "passes": a.passes, "seeds": list(range(a.passes)),
        "integrator": "path, max_depth -1", "filter": "box",
        "seconds": sum(seconds), "seconds_per_pass": seconds,
        "mean": ref.reshape(-1, 3).mean(axis=0).tolist(),
        "mean_std_error": (means.std(axis=0, ddof=1) / np.sqrt(a.passes)).tolist()
        if a.passes > 1 else None,
    }
    json.dump(info, open(os.path.join(a.out, "reference.json"), "w"), indent=1)
    print(json.dumps(info["mean"]), file=sys.stderr)


if __name__ == "__main__":
    main()
