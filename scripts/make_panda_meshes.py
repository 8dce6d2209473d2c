#!/usr/bin/python3
"""Writes the project's own Franka Panda meshes (simple solids) into assets/panda/meshes/visual/*.obj.

Each link is a handful of cylinders, boxes and spheres placed in that link's URDF frame (the frames of
Franka's modified-DH table, see assets/panda/panda.urdf). The shapes follow the arm's outline closely
enough to render a recognisable Panda; the URDF's <collision> primitives are the same solids (see the
SOLIDS table: keep the two in step when changing one). Meshes are in metres, z up, outward normals.

Usage: /usr/bin/python3 scripts/make_panda_meshes.py [output_dir]
"""
import math
import os
import sys

SEGMENTS = 24  # facets around a cylinder / sphere: smooth enough at 640x480, about 5 k triangles total

# name -> list of solids in the link frame.
#   ("cyl", axis, centre, radius, length)   axis in {"x","y","z"}
#   ("box", centre, size)
#   ("sph", centre, radius)
SOLIDS = {
    "link0": [("cyl", "z", (-0.04, 0.0, 0.07), 0.075, 0.14),
              ("box", (-0.12, 0.0, 0.05), (0.10, 0.13, 0.10))],
    "link1": [("cyl", "z", (0.0, 0.0, -0.12), 0.06, 0.15),
              ("cyl", "y", (0.0, 0.0, 0.0), 0.06, 0.13)],
    "link2": [("cyl", "z", (0.0, 0.0, 0.0), 0.06, 0.13),
              ("cyl", "y", (0.0, -0.10, 0.0), 0.06, 0.15)],
    "link3": [("cyl", "z", (0.0, 0.0, -0.09), 0.06, 0.14),
              ("cyl", "y", (0.0825, 0.0, 0.0), 0.055, 0.12),
              ("box", (0.04, 0.0, -0.02), (0.08, 0.10, 0.06))],
    "link4": [("cyl", "z", (0.0, 0.0, 0.0), 0.055, 0.12),
              ("cyl", "y", (-0.0825, 0.07, 0.0), 0.055, 0.14),
              ("box", (-0.04, 0.03, 0.0), (0.08, 0.08, 0.10))],
    "link5": [("cyl", "z", (0.0, 0.035, -0.18), 0.05, 0.20),
              ("cyl", "z", (0.0, 0.0, 0.0), 0.055, 0.10),
              ("box", (0.0, 0.03, -0.07), (0.09, 0.07, 0.08))],
    "link6": [("cyl", "z", (0.0, 0.0, 0.0), 0.05, 0.10),
              ("box", (0.045, 0.0, 0.0), (0.09, 0.08, 0.08)),
              ("cyl", "y", (0.088, 0.0, 0.0), 0.045, 0.09)],
    "link7": [("cyl", "z", (0.0, 0.0, 0.06), 0.045, 0.09),
              ("cyl", "z", (0.0, 0.0, 0.1), 0.04, 0.014)],
    "hand": [("box", (0.0, 0.0, 0.03), (0.06, 0.20, 0.056)),
             ("cyl", "z", (0.0, 0.0, 0.004), 0.04, 0.008)],
    "finger": [("box", (0.0, 0.012, 0.026), (0.02, 0.02, 0.052))],
}


def rotate_to_axis(p, axis):
    """Maps a point of a z-axis solid to one along `axis`."""
    x, y, z = p
    if axis == "x":
        return (z, x, y)
    if axis == "y":
        return (y, z, x)
    return (x, y, z)


class Mesh:
    def __init__(self):
        self.vertices = []
        self.faces = []  # triangles, counter-clockwise seen from outside

    def add(self, vertices, faces):
        base = len(self.vertices)
        self.vertices.extend(vertices)
        self.faces.extend(tuple(base + i for i in f) for f in faces)

    def cylinder(self, axis, centre, radius, length):
        n = SEGMENTS
        h = length / 2
        ring = [(radius * math.cos(2 * math.pi * i / n), radius * math.sin(2 * math.pi * i / n)) for i in range(n)]
        verts = [(x, y, -h) for x, y in ring] + [(x, y, h) for x, y in ring] + [(0, 0, -h), (0, 0, h)]
        faces = []
        for i in range(n):
            j = (i + 1) % n
            faces += [(i, j, n + j), (i, n + j, n + i)]
            faces += [(2 * n, j, i), (2 * n + 1, n + i, n + j)]
        self.add([tuple(c + d for c, d in zip(centre, rotate_to_axis(v, axis))) for v in verts], faces)

    def box(self, centre, size):
        hx, hy, hz = (s / 2 for s in size)
        verts = [(sx * hx, sy * hy, sz * hz) for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
        quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
        faces = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
        self.add([tuple(c + d for c, d in zip(centre, v)) for v in verts], faces)

    def sphere(self, centre, radius):
        n = SEGMENTS
        rings = n // 2
        verts = []
        for r in range(rings + 1):
            theta = math.pi * r / rings
            for s in range(n):
                phi = 2 * math.pi * s / n
                verts.append((radius * math.sin(theta) * math.cos(phi), radius * math.sin(theta) * math.sin(phi),
                              radius * math.cos(theta)))
        faces = []
        for r in range(rings):
            for s in range(n):
                a, b = r * n + s, r * n + (s + 1) % n
                c, d = a + n, b + n
                faces += [(a, c, d), (a, d, b)]
        self.add([tuple(c + d for c, d in zip(centre, v)) for v in verts], faces)

    def obj_text(self, name):
        lines = [f"# isc3 Panda {name}: simple solids, metres, written by scripts/make_panda_meshes.py", f"o {name}"]
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in self.vertices]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in self.faces]
        return "\n".join(lines) + "\n"


def build(name):
    mesh = Mesh()
    for solid in SOLIDS[name]:
        kind = solid[0]
        if kind == "cyl":
            mesh.cylinder(*solid[1:])
        elif kind == "box":
            mesh.box(*solid[1:])
        elif kind == "sph":
            mesh.sphere(*solid[1:])
        else:
            raise ValueError(f"unknown solid {kind} in {name}")
    return mesh


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "assets", "panda", "meshes", "visual")
    os.makedirs(out_dir, exist_ok=True)
    total = 0
    for name in SOLIDS:
        mesh = build(name)
        path = os.path.join(out_dir, name + ".obj")
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write(mesh.obj_text(name))
        os.replace(tmp, path)  # atomic: a reader never sees half a mesh
        total += len(mesh.faces)
        print(f"{path}: {len(mesh.vertices)} vertices, {len(mesh.faces)} triangles")
    print(f"total {total} triangles")


if __name__ == "__main__":
    main()
