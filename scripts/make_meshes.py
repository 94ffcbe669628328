#!/usr/bin/env python3
"""Generates the mesh objects of graspd (python3, standard library only, deterministic).

Writes, in metres, into assets/objects/meshes/ (or the folder given as the first argument):

  bottle.obj  convex lathe-revolved bottle, 7 cm tall, 5 cm across, origin at its centroid
  mug.stl     binary STL, a cup with a handle: NOT convex (the engine uses its hull and warns);
              two closed shells (cup, handle) whose ends are sunk into the cup wall
  rock.ply    ASCII PLY, an irregular convex rock: the exact convex hull (integer arithmetic) of
              60 seeded random points on a perturbed ellipsoid, ~8 x 6.5 x 5.5 cm
  cube.gltf   glTF 2.0, a 4 cm cube, positions/normals/indices in an embedded base64 buffer

Every surface is closed (each edge shared by exactly two triangles, with opposite directions)
and its triangles are counter-clockwise seen from outside (positive signed volume). The script
checks this, and convexity for the convex ones, before writing anything.
"""

import base64
import json
import math
import os
import random
import struct
import sys

# --------------------------------------------------------------------------------------------
# small vector helpers


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def unit(a):
    n = math.sqrt(dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


# --------------------------------------------------------------------------------------------
# checks


def weld(vertices, triangles, tol=1e-9):
    """Merges coincident vertices (for meshes written with per-face vertices)."""
    key_of = {}
    remap = []
    for v in vertices:
        key = tuple(round(c / tol) for c in v)
        remap.append(key_of.setdefault(key, len(key_of)))
    return [tuple(remap[i] for i in t) for t in triangles]


def check_closed(name, vertices, triangles):
    """Each directed edge once, and its reverse once: closed, consistently oriented."""
    tris = weld(vertices, triangles)
    edges = {}
    for t in tris:
        if len(set(t)) != 3:
            raise SystemExit(f"{name}: degenerate triangle {t}")
        for k in range(3):
            e = (t[k], t[(k + 1) % 3])
            edges[e] = edges.get(e, 0) + 1
    for (a, b), n in edges.items():
        if n != 1 or edges.get((b, a), 0) != 1:
            raise SystemExit(f"{name}: edge {a}-{b} is not shared by exactly two opposite triangles")


def signed_volume(vertices, triangles):
    return sum(dot(vertices[a], cross(vertices[b], vertices[c])) for a, b, c in triangles) / 6.0


def centroid(vertices, triangles):
    vol = 0.0
    c = [0.0, 0.0, 0.0]
    for a, b, cc in triangles:
        pa, pb, pc = vertices[a], vertices[b], vertices[cc]
        v = dot(pa, cross(pb, pc)) / 6.0
        vol += v
        for i in range(3):
            c[i] += v * (pa[i] + pb[i] + pc[i]) / 4.0
    return tuple(x / vol for x in c)


def check_outward(name, vertices, triangles):
    if signed_volume(vertices, triangles) <= 0.0:
        raise SystemExit(f"{name}: triangles are not counter-clockwise seen from outside")


def check_convex(name, vertices, triangles, tol=1e-9):
    for a, b, c in triangles:
        n = cross(sub(vertices[b], vertices[a]), sub(vertices[c], vertices[a]))
        length = math.sqrt(dot(n, n))
        for p in vertices:
            if dot(n, sub(p, vertices[a])) / length > tol:
                raise SystemExit(f"{name}: not convex (a vertex is outside a face plane)")


# --------------------------------------------------------------------------------------------
# shapes


def lathe(profile, segments, vertices=None, triangles=None):
    """Surface of revolution about z. `profile` is [(r, z), ...] from one pole (r = 0) to the
    other, walked so that the solid is on the left (outer wall upwards, inner wall downwards).
    Appends to `vertices`/`triangles` and returns them."""
    vertices = [] if vertices is None else vertices
    triangles = [] if triangles is None else triangles
    assert profile[0][0] == 0.0 and profile[-1][0] == 0.0
    first = len(vertices)
    vertices.append((0.0, 0.0, profile[0][1]))
    rings = []
    for r, z in profile[1:-1]:
        ring = []
        for j in range(segments):
            a = 2.0 * math.pi * j / segments
            ring.append(len(vertices))
            vertices.append((r * math.cos(a), r * math.sin(a), z))
        rings.append(ring)
    last = len(vertices)
    vertices.append((0.0, 0.0, profile[-1][1]))
    n = segments
    for j in range(n):
        triangles.append((first, rings[0][(j + 1) % n], rings[0][j]))
    for lo, hi in zip(rings, rings[1:]):
        for j in range(n):
            k = (j + 1) % n
            triangles.append((lo[j], lo[k], hi[k]))
            triangles.append((lo[j], hi[k], hi[j]))
    for j in range(n):
        triangles.append((rings[-1][j], rings[-1][(j + 1) % n], last))
    return vertices, triangles


def bottle():
    # (r, z): concave r(z) (slopes strictly decreasing), so the solid is convex.
    profile = [(0.0, -0.035), (0.022, -0.035), (0.025, -0.032), (0.025, 0.005), (0.0225, 0.014),
               (0.0185, 0.022), (0.0135, 0.029), (0.0085, 0.035), (0.0, 0.035)]
    vertices, triangles = lathe(profile, 20)
    c = centroid(vertices, triangles)
    dz = round(c[2], 4)  # origin at the centroid (to 0.1 mm)
    vertices = [(x, y, z - dz) for x, y, z in vertices]
    return vertices, triangles


def mug():
    r_out, r_in, h, bottom = 0.030, 0.025, 0.075, 0.005
    z0, z1 = -h / 2, h / 2
    cup = [(0.0, z0), (r_out, z0), (r_out, z1), (r_in, z1), (r_in, z0 + bottom), (0.0, z0 + bottom)]
    vertices, triangles = lathe(cup, 32)
    # Handle: a tube of radius 4 mm along a half circle of radius 22 mm in the x-z plane, centred on
    # the outer wall at x = r_out; its capped ends (at +-95 deg) lie inside the cup wall.
    arc_r, tube_r, sections, around = 0.022, 0.004, 12, 8
    phis = [math.radians(-95.0 + 190.0 * i / sections) for i in range(sections + 1)]
    ring_ids = []
    for phi in phis:
        n1 = (math.cos(phi), 0.0, math.sin(phi))  # from the arc centre outwards
        n2 = (0.0, 1.0, 0.0)                      # (n1, n2, tangent) is right handed
        c = (r_out + arc_r * n1[0], 0.0, arc_r * n1[2])
        ring = []
        for k in range(around):
            a = 2.0 * math.pi * k / around
            ring.append(len(vertices))
            vertices.append(tuple(c[i] + tube_r * (math.cos(a) * n1[i] + math.sin(a) * n2[i])
                                  for i in range(3)))
        ring_ids.append((ring, c))
    for (lo, _), (hi, _) in zip(ring_ids, ring_ids[1:]):
        for k in range(around):
            m = (k + 1) % around
            triangles.append((lo[k], lo[m], hi[m]))
            triangles.append((lo[k], hi[m], hi[k]))
    (ring0, c0), (ring1, c1) = ring_ids[0], ring_ids[-1]
    i0 = len(vertices)
    vertices.append(c0)
    i1 = len(vertices)
    vertices.append(c1)
    for k in range(around):
        m = (k + 1) % around
        triangles.append((i0, ring0[m], ring0[k]))
        triangles.append((i1, ring1[k], ring1[m]))
    return vertices, triangles


def orient(a, b, c, d):
    """Exact (integer) orientation: > 0 when d is on the side the normal (b-a)x(c-a) points to."""
    return dot(cross(sub(b, a), sub(c, a)), sub(d, a))


def convex_hull(points):
    """Incremental 3-D convex hull with exact integer predicates. Returns outward CCW triangles
    (indices into points). Points on the hull surface but not corners are dropped."""
    n = len(points)
    i0 = 0
    i1 = max(range(n), key=lambda i: dot(sub(points[i], points[i0]), sub(points[i], points[i0])))

    def area2(i):
        c = cross(sub(points[i1], points[i0]), sub(points[i], points[i0]))
        return dot(c, c)
    i2 = max(range(n), key=area2)
    i3 = max(range(n), key=lambda i: abs(orient(points[i0], points[i1], points[i2], points[i])))
    if orient(points[i0], points[i1], points[i2], points[i3]) == 0:
        raise SystemExit("rock: degenerate point set")
    if orient(points[i0], points[i1], points[i2], points[i3]) > 0:
        i1, i2 = i2, i1
    faces = {(i0, i1, i2), (i0, i3, i1), (i1, i3, i2), (i2, i3, i0)}
    for p in range(n):
        if p in (i0, i1, i2, i3):
            continue
        visible = {f for f in faces if orient(points[f[0]], points[f[1]], points[f[2]], points[p]) > 0}
        if not visible:
            continue
        edges = set()
        for a, b, c in visible:
            edges.update(((a, b), (b, c), (c, a)))
        horizon = [e for e in edges if (e[1], e[0]) not in edges]
        faces -= visible
        faces.update((a, b, p) for a, b in horizon)
    return sorted(faces)


def rock():
    rng = random.Random(1996)
    radii = (0.040, 0.032, 0.027)
    pts = []
    for _ in range(60):
        z = 2.0 * rng.random() - 1.0
        a = 2.0 * math.pi * rng.random()
        s = math.sqrt(1.0 - z * z)
        d = (s * math.cos(a), s * math.sin(a), z)
        bump = 1.0 + 0.18 * (rng.random() - 0.5)
        # integer micrometres: exact hull predicates
        pts.append(tuple(int(round(1e6 * radii[i] * d[i] * bump)) for i in range(3)))
    tris = convex_hull(pts)
    used = sorted({i for t in tris for i in t})
    index = {old: new for new, old in enumerate(used)}
    ipts = [pts[i] for i in used]
    itris = [tuple(index[i] for i in t) for t in tris]
    for a, b, c in itris:  # exact convexity check
        for q in ipts:
            if orient(ipts[a], ipts[b], ipts[c], q) > 0:
                raise SystemExit("rock: hull is not convex")
    # origin at the centroid, rounded to whole micrometres (keeps the coordinates exact)
    c = centroid([tuple(float(x) for x in p) for p in ipts], itris)
    shift = tuple(int(round(x)) for x in c)
    vertices = [tuple((p[i] - shift[i]) * 1e-6 for i in range(3)) for p in ipts]
    return vertices, itris


def cube(half=0.02):
    vertices, normals, triangles = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = [0.0, 0.0, 0.0]
            n[axis] = sign
            u = [0.0, 0.0, 0.0]
            u[(axis + 1) % 3] = 1.0
            v = list(cross(n, u))  # (u, v, n) right handed: u x v = n, so CCW seen from outside
            base = len(vertices)
            for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                vertices.append(tuple(half * (n[i] + su * u[i] + sv * v[i]) for i in range(3)))
                normals.append(tuple(n))
            triangles += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return vertices, normals, triangles


# --------------------------------------------------------------------------------------------
# writers


def fmt(x):
    s = "%.6f" % x
    return "0.000000" if s == "-0.000000" else s


def write_obj(path, vertices, triangles, comment):
    with open(path, "w", newline="\n") as f:
        f.write(f"# {comment}\n# generated by scripts/make_meshes.py; units: metres\n")
        f.write("o bottle\n")
        for v in vertices:
            f.write("v %s %s %s\n" % tuple(fmt(c) for c in v))
        for t in triangles:
            f.write("f %d %d %d\n" % tuple(i + 1 for i in t))


def write_stl(path, vertices, triangles, comment):
    header = comment.encode("ascii")[:80].ljust(80, b" ")
    assert not header.startswith(b"solid")
    with open(path, "wb") as f:
        f.write(header)
        f.write(struct.pack("<I", len(triangles)))
        for a, b, c in triangles:
            pa, pb, pc = vertices[a], vertices[b], vertices[c]
            n = unit(cross(sub(pb, pa), sub(pc, pa)))
            f.write(struct.pack("<12fH", *n, *pa, *pb, *pc, 0))


def write_ply(path, vertices, triangles, comment):
    with open(path, "w", newline="\n") as f:
        f.write("ply\nformat ascii 1.0\n")
        f.write(f"comment {comment}\ncomment generated by scripts/make_meshes.py; units: metres\n")
        f.write(f"element vertex {len(vertices)}\nproperty float x\nproperty float y\nproperty float z\n")
        f.write(f"element face {len(triangles)}\nproperty list uchar int vertex_indices\nend_header\n")
        for v in vertices:
            f.write("%s %s %s\n" % tuple(fmt(c) for c in v))
        for t in triangles:
            f.write("3 %d %d %d\n" % t)


def write_gltf(path, vertices, normals, triangles):
    pos = b"".join(struct.pack("<3f", *v) for v in vertices)
    nrm = b"".join(struct.pack("<3f", *n) for n in normals)
    idx = b"".join(struct.pack("<3H", *t) for t in triangles)
    data = pos + nrm + idx
    lo = [min(v[i] for v in vertices) for i in range(3)]
    hi = [max(v[i] for v in vertices) for i in range(3)]
    doc = {
        "asset": {"version": "2.0", "generator": "graspd scripts/make_meshes.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "cube", "mesh": 0}],
        "meshes": [{"name": "cube_4cm", "primitives": [
            {"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "mode": 4}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(vertices), "type": "VEC3",
             "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": len(normals), "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 3 * len(triangles), "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos), "byteLength": len(nrm), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos) + len(nrm), "byteLength": len(idx), "target": 34963},
        ],
        "buffers": [{"byteLength": len(data),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode("ascii")}],
    }
    with open(path, "w", newline="\n") as f:
        f.write(json.dumps(doc, indent=1) + "\n")


def extent(vertices):
    return tuple(max(v[i] for v in vertices) - min(v[i] for v in vertices) for i in range(3))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "assets", "objects", "meshes")
    os.makedirs(out, exist_ok=True)

    v, t = bottle()
    check_closed("bottle", v, t)
    check_outward("bottle", v, t)
    check_convex("bottle", v, t)
    write_obj(os.path.join(out, "bottle.obj"), v, t, "graspd bottle: convex lathe, 7 cm tall, 5 cm across")
    print("bottle.obj  %4d vertices %4d triangles, extent %.3f x %.3f x %.3f m" % ((len(v), len(t)) + extent(v)))

    v, t = mug()
    check_closed("mug", v, t)
    check_outward("mug", v, t)
    write_stl(os.path.join(out, "mug.stl"), v, t, "graspd mug (cup + handle, non-convex), metres")
    print("mug.stl     %4d vertices %4d triangles, extent %.3f x %.3f x %.3f m" % ((len(v), len(t)) + extent(v)))

    v, t = rock()
    check_closed("rock", v, t)
    check_outward("rock", v, t)
    check_convex("rock", v, t, tol=1e-7)
    if len(v) - len(t) * 3 // 2 + len(t) != 2:
        raise SystemExit("rock: Euler characteristic is not 2")
    write_ply(os.path.join(out, "rock.ply"), v, t, "graspd rock: convex hull of 60 seeded points")
    print("rock.ply    %4d vertices %4d triangles, extent %.3f x %.3f x %.3f m" % ((len(v), len(t)) + extent(v)))

    v, n, t = cube()
    check_closed("cube", v, t)
    check_outward("cube", v, t)
    check_convex("cube", v, t)
    write_gltf(os.path.join(out, "cube.gltf"), v, n, t)
    print("cube.gltf   %4d vertices %4d triangles, extent %.3f x %.3f x %.3f m" % ((len(v), len(t)) + extent(v)))


if __name__ == "__main__":
    main()
