#!/usr/bin/env python3
"""Writes the case's closed triangle surfaces (ASCII STL) into constant/triSurface/:

* water.stl    -- the water column, a box 0.1461 x 0.292 x 0.146 m at the left wall;
* cylinder.stl -- a vertical cylinder, radius 0.03 m, axis (0.38, y, 0.073), 0 <= y <= 0.12 m,
                  64 segments, closed by two caps.

Standard library only; run by Allrun (the committed files are its output).
"""
import math
import pathlib

OUT = pathlib.Path(__file__).resolve().parents[1] / "constant" / "triSurface"


def write_stl(path, name, triangles):
    def normal(a, b, c):
        u = [b[i] - a[i] for i in range(3)]
        v = [c[i] - a[i] for i in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        l = math.sqrt(sum(x * x for x in n)) or 1.0
        return [x / l for x in n]

    lines = [f"solid {name}"]
    for a, b, c in triangles:
        n = normal(a, b, c)
        lines.append(f"  facet normal {n[0]:.9g} {n[1]:.9g} {n[2]:.9g}")
        lines.append("    outer loop")
        for p in (a, b, c):
            lines.append(f"      vertex {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}")
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append(f"endsolid {name}")
    path.write_text("\n".join(lines) + "\n")


def box(lo, hi):
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    tris = []
    for a, b, c, d in quads:  # outward, counter-clockwise
        tris += [(v[a], v[b], v[c]), (v[a], v[c], v[d])]
    return tris


def cylinder(cx, cz, r, y0, y1, n=64):
    ring = [(cx + r * math.cos(2 * math.pi * k / n), cz + r * math.sin(2 * math.pi * k / n))
            for k in range(n)]
    tris = []
    for k in range(n):
        (xa, za), (xb, zb) = ring[k], ring[(k + 1) % n]
        a0, b0, a1, b1 = (xa, y0, za), (xb, y0, zb), (xa, y1, za), (xb, y1, zb)
        tris += [(a0, a1, b1), (a0, b1, b0)]          # side, outward
        tris += [((cx, y1, cz), b1, a1)]              # top cap, normal +y
        tris += [((cx, y0, cz), a0, b0)]              # bottom cap, normal -y
    return tris


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    write_stl(OUT / "water.stl", "water", box((0, 0, 0), (0.1461, 0.292, 0.146)))
    write_stl(OUT / "cylinder.stl", "cylinder", cylinder(0.38, 0.073, 0.03, 0.0, 0.12))
    print(f"wrote {OUT / 'water.stl'} and {OUT / 'cylinder.stl'}")
