"""Writes data/scenes/meshes/settling_tank.stl: a closed settling tank, a cylinder on a conical
hopper, as a binary STL in micrometres (the scene reads it with mesh_unit_m = 1e-6).

    python3 tools/settling_tank_mesh.py [OUT.stl] [SEGMENTS]

Shape (um): radius 15; the cylinder from z = 10 to 40 with a flat lid; the hopper narrowing from
radius 15 at z = 10 to a flat floor of radius 3 at z = 0. SEGMENTS (default 96) flat facets go
round; the circles are the polygons' circumscribed circles (corners on the circle). Triangles are
wound outward. Standard library only. Also prints the polygonal solid's volume by the prism and
frustum formulas, the figure tests/vessel.rs checks the engine's volume against.
"""
import math
import struct
import sys

RADIUS, FLOOR_RADIUS, HOPPER, HEIGHT = 15.0, 3.0, 10.0, 40.0


def rings(segments):
    """The tank's corner rings (radius, z), floor to lid."""
    return [(FLOOR_RADIUS, 0.0), (RADIUS, HOPPER), (RADIUS, HEIGHT)]


def triangles(segments):
    corners = []
    for r, z in rings(segments):
        corners.append([(r * math.cos(2 * math.pi * k / segments), r * math.sin(2 * math.pi * k / segments), z) for k in range(segments)])
    out = []
    # Side bands between consecutive rings, wound so the normals point away from the axis.
    for lower, upper in zip(corners, corners[1:]):
        for k in range(segments):
            a, b = lower[k], lower[(k + 1) % segments]
            c, d = upper[k], upper[(k + 1) % segments]
            out.append((a, b, d))
            out.append((a, d, c))
    # Floor (normal -z) and lid (normal +z) as fans round their centres.
    floor_centre, lid_centre = (0.0, 0.0, 0.0), (0.0, 0.0, HEIGHT)
    for k in range(segments):
        f, g = corners[0][k], corners[0][(k + 1) % segments]
        out.append((floor_centre, g, f))
        l, m = corners[-1][k], corners[-1][(k + 1) % segments]
        out.append((lid_centre, l, m))
    return out


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    u, v = (bx - ax, by - ay, bz - az), (cx - ax, cy - ay, cz - az)
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    length = math.sqrt(sum(x * x for x in n))
    return tuple(x / length for x in n)


def polygon_area(r, segments):
    return 0.5 * segments * r * r * math.sin(2 * math.pi / segments)


def volume(segments):
    """The polygonal tank's volume (um^3): a prism on a frustum of regular polygons."""
    lid, floor = polygon_area(RADIUS, segments), polygon_area(FLOOR_RADIUS, segments)
    prism = lid * (HEIGHT - HOPPER)
    frustum = HOPPER / 3.0 * (lid + floor + math.sqrt(lid * floor))
    return prism + frustum


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "data/scenes/meshes/settling_tank.stl"
    segments = int(sys.argv[2]) if len(sys.argv) > 2 else 96
    tris = triangles(segments)
    with open(out, "wb") as f:
        f.write(b"flocdem settling tank, um".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(t)))
            for corner in t:
                f.write(struct.pack("<3f", *corner))
            f.write(struct.pack("<H", 0))
    print(f"{out}: {len(tris)} triangles, volume {volume(segments):.6f} um^3")


if __name__ == "__main__":
    main()
