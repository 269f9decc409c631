"""Where a chapter 5 render's instructions go, from a callgrind output file (written with
--demangle=no; event Ir), for tools/instructions.sh:

    python3 tools/callgrind_queries.py CALLGRIND_OUT src/render/geometry/bvh.rs

prints one line of JSON: the whole run's instructions; the calls of the tree's closest-hit
and shadow-ray queries and the instructions each kind executed, inclusive (both are
Bvh::traverse, told apart by the line of bvh.rs that calls it: traverse::<false> or
traverse::<true>); and the instructions of triangle.rs's code, the triangle tests, wherever
the compiler inlined it.
"""
import json
import re
import sys

path, bvh_rs = sys.argv[1], sys.argv[2]
# The lines of bvh.rs that call traverse::<false> (closest hit) and traverse::<true> (shadow)
shadow_at = {}
for n, text in enumerate(open(bvh_rs), 1):
    m = re.search(r"self\.traverse::<(false|true)>", text)
    if m:
        shadow_at[n] = m.group(1) == "true"

# Callgrind names a file or function once as "(id) name", then by "(id)" alone
names = {}


def name(kind, rest):
    m = re.match(r"\((\d+)\)(?: (.*))?", rest)
    if not m:
        return rest
    if m.group(2) is not None:
        names[(kind, m.group(1))] = m.group(2)
    return names[(kind, m.group(1))]


fl = fi = fn = cfn = None
pending_call = None
last_line = 0
total = 0
self_by_file = {}
# callee -> [(call site's file, its line, calls, inclusive instructions)]
calls_into = {}


def position(token):
    """A cost line's source line: absolute, relative (+N, -N) or the same (*)."""
    global last_line
    if token == "*":
        return last_line
    if token[0] in "+-":
        last_line += int(token)
    else:
        last_line = int(token)
    return last_line


for raw in open(path):
    line = raw.rstrip("\n")
    if not line or line[0] == "#":
        continue
    if line.startswith(("summary:", "totals:")):
        total = int(line.split(":", 1)[1].split()[0])
        continue
    key, eq, rest = line.partition("=")
    if eq and " " not in key:
        if key == "fl":
            fl = fi = name("fl", rest)
        elif key in ("fi", "fe"):
            fi = name("fl", rest)
        elif key == "fn":
            fn = name("fn", rest)
            fi = fl
        elif key == "cfn":
            cfn = name("fn", rest)
        elif key in ("cfi", "cfl"):
            name("fl", rest)
        elif key == "calls":
            pending_call = int(rest.split()[0])
        continue
    if not (line[0].isdigit() or line[0] in "+-*"):
        continue
    parts = line.split()
    at = position(parts[0])
    ir = int(parts[1]) if len(parts) > 1 else 0
    if pending_call is not None:
        # The line after calls= is the call's site and its inclusive cost
        calls_into.setdefault(cfn, []).append((fi, at, pending_call, ir))
        pending_call = None
        continue
    self_by_file[fi] = self_by_file.get(fi, 0) + ir

queries = {}
for callee, sites in calls_into.items():
    if "3bvh3Bvh8traverse" not in callee:
        continue
    for site, at, count, ir in sites:
        if not (site and site.endswith("render/geometry/bvh.rs") and at in shadow_at):
            sys.exit(f"{path}: Bvh::traverse called from {site}:{at}, not one of its queries")
        q = queries.setdefault("shadow" if shadow_at[at] else "closest_hit", {})
        q["queries"] = q.get("queries", 0) + count
        q["instructions"] = q.get("instructions", 0) + ir
triangles = sum(v for f, v in self_by_file.items() if f and f.endswith("render/geometry/triangle.rs"))
print(json.dumps({"instructions": total, "closest_hit": queries.get("closest_hit"),
                  "shadow": queries.get("shadow"), "triangle_tests": triangles}))
