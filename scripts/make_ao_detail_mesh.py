#!/usr/bin/env python3
"""Writes experiments/scenes/ao-detail/greebles.ply: a 1 x 1 tile of fine relief (ridges, pits and a
field of thin pillars) as a binary little-endian PLY without normals, so mcverify and Mitsuba both
compute angle-weighted vertex normals. Deterministic (fixed seed); rerun only to change the mesh."""
import struct

import numpy as np

N = 56  # grid cells per side
rng = np.random.default_rng(5)
xs = np.linspace(-1.0, 1.0, N + 1)
X, Y = np.meshgrid(xs, xs, indexing="xy")
# Ridges and pits: narrow features a few cells wide, where AO darkens creases.
H = 0.06 * np.sin(9.0 * X) * np.cos(7.0 * Y) + 0.04 * np.sin(23.0 * (X + 0.3 * Y))
H = np.maximum(H, -0.02)
verts = [(x, y, h) for x, y, h in zip(X.ravel(), Y.ravel(), H.ravel())]
faces = []
for j in range(N):
    for i in range(N):
        a = j * (N + 1) + i
        b, c, d = a + 1, a + N + 2, a + N + 1
        faces.append((a, b, c, d))
# Thin pillars (boxes 1/80 wide, up to 0.25 tall) scattered over the tile.
for k in range(40):
    cx, cy = rng.uniform(-0.9, 0.9, 2)
    w = 0.0125
    h = rng.uniform(0.08, 0.25)
    base = len(verts)
    for dz in (0.0, h):
        for dx, dy in ((-w, -w), (w, -w), (w, w), (-w, w)):
            verts.append((cx + dx, cy + dy, -0.02 + dz))
    b0, t0 = base, base + 4
    faces.append((t0, t0 + 1, t0 + 2, t0 + 3))  # top, facing +z
    for e in range(4):
        n = (e + 1) % 4
        faces.append((b0 + e, b0 + n, t0 + n, t0 + e))  # sides, facing outward
with open("experiments/scenes/ao-detail/greebles.ply", "wb") as f:
    f.write(b"ply\nformat binary_little_endian 1.0\ncomment mcverify AO detail tile (scripts/make_ao_detail_mesh.py)\n")
    f.write(f"element vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n".encode())
    f.write(f"element face {2 * len(faces)}\nproperty list uchar int vertex_indices\nend_header\n".encode())
    for v in verts:
        f.write(struct.pack("<3f", *v))
    # Triangles: Mitsuba's PLY loader accepts triangle meshes only.
    for a, b, c, d in faces:
        f.write(struct.pack("<B3i", 3, a, b, c))
        f.write(struct.pack("<B3i", 3, a, c, d))
print(len(verts), "vertices,", 2 * len(faces), "triangles")
