"""Small numpy-only mesh generators and a tiny OFF reader for the tests.

Every generator returns ``(V, F)`` with ``V`` a float64 array of shape (n, 3) and
``F`` an int64 array of shape (m, 3) of 0-based vertex ids. Faces are consistently
oriented; closed meshes have outward normals (face vector ``(v1-v0) x (v2-v0)``
points away from the centre). No mesh has unreferenced vertices, repeated vertices
in a face, zero-area faces or non-manifold edges.

Functions
---------
grid_plane(nx, ny, sx, sy)           flat open square grid in z = 0, normals +z
tube(n_around, n_along, radius, length)  open cylinder along z, outward normals
capsule(n_around, n_along, n_cap, radius, length)  closed tube with round caps
icosphere(subdiv, radius)            closed subdivided icosahedron
ellipsoid(subdiv, a, b, c)           icosphere scaled by (a, b, c)
two_spheres(subdiv, radius, offset)  two disjoint icospheres in one mesh
load_off(path)                       minimal OFF reader (triangles only)
"""

import numpy as np

__all__ = [
    "grid_plane",
    "tube",
    "capsule",
    "icosphere",
    "ellipsoid",
    "two_spheres",
    "load_off",
    "face_normals",
]


def face_normals(V, F):
    """Un-normalized face vectors (v1 - v0) x (v2 - v0), shape (m, 3)."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    return np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])


def grid_plane(nx, ny, sx=1.0, sy=1.0):
    """Flat grid in the plane z = 0 covering [0, sx] x [0, sy].

    ``nx`` x ``ny`` squares (so (nx+1)*(ny+1) vertices), each split into two
    triangles along the same diagonal. Vertex id of grid point (i, j), i along x,
    j along y, is ``j * (nx + 1) + i``. Faces are oriented with normal +z.
    """
    nx, ny = int(nx), int(ny)
    if nx < 1 or ny < 1:
        raise ValueError("grid_plane needs nx, ny >= 1")
    xs = np.linspace(0.0, sx, nx + 1)
    ys = np.linspace(0.0, sy, ny + 1)
    X, Y = np.meshgrid(xs, ys)  # shape (ny+1, nx+1), index [j, i]
    V = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    i = i.ravel()
    j = j.ravel()
    v00 = j * (nx + 1) + i
    v10 = v00 + 1
    v01 = v00 + (nx + 1)
    v11 = v01 + 1
    f1 = np.column_stack([v00, v10, v11])
    f2 = np.column_stack([v00, v11, v01])
    F = np.empty((2 * len(v00), 3), dtype=np.int64)
    F[0::2] = f1
    F[1::2] = f2
    return V.astype(np.float64), F


def tube(n_around, n_along, radius=1.0, length=4.0):
    """Open cylinder of the given radius along z, from z = 0 to z = length.

    ``n_along`` rings (>= 2) of ``n_around`` vertices (>= 3) each; ring k is at
    z = k * length / (n_along - 1), vertex j of ring k has id ``k * n_around + j``
    and angle ``2 pi j / n_around``. Faces are oriented with outward normals.
    The two end rings are the mesh boundary.
    """
    n_around, n_along = int(n_around), int(n_along)
    if n_around < 3 or n_along < 2:
        raise ValueError("tube needs n_around >= 3 and n_along >= 2")
    theta = 2.0 * np.pi * np.arange(n_around) / n_around
    zs = np.linspace(0.0, length, n_along)
    V = np.empty((n_along * n_around, 3))
    for k, z in enumerate(zs):
        V[k * n_around:(k + 1) * n_around] = np.column_stack(
            [radius * np.cos(theta), radius * np.sin(theta), np.full(n_around, z)])
    F = _ring_strip_faces(n_around, n_along, 0)
    return V, F


def _ring_strip_faces(n_around, n_rings, offset):
    """Faces joining consecutive rings (ring k -> ring k+1 goes +z), outward."""
    faces = []
    j = np.arange(n_around)
    jn = (j + 1) % n_around
    for k in range(n_rings - 1):
        a = offset + k * n_around + j
        b = offset + k * n_around + jn
        c = offset + (k + 1) * n_around + j
        d = offset + (k + 1) * n_around + jn
        faces.append(np.column_stack([a, b, c]))
        faces.append(np.column_stack([b, d, c]))
    return np.vstack(faces).astype(np.int64)


def capsule(n_around=16, n_along=9, n_cap=4, radius=1.0, length=4.0):
    """Closed tube: a cylinder (as :func:`tube`) closed by two hemispherical caps.

    The cylinder part runs from z = 0 to z = length with ``n_along`` rings; each
    cap adds ``n_cap - 1`` shrinking rings and a pole vertex (the bottom pole at
    z = -radius, the top at z = length + radius). Outward normals.
    """
    n_around, n_along, n_cap = int(n_around), int(n_along), int(n_cap)
    if n_cap < 1:
        raise ValueError("capsule needs n_cap >= 1")
    theta = 2.0 * np.pi * np.arange(n_around) / n_around
    rings_z = []
    rings_r = []
    # bottom cap rings, from near the pole to the cylinder (exclusive)
    for c in range(1, n_cap):
        phi = (np.pi / 2) * c / n_cap  # angle from the pole
        rings_r.append(radius * np.sin(phi))
        rings_z.append(-radius * np.cos(phi))
    for z in np.linspace(0.0, length, n_along):
        rings_r.append(radius)
        rings_z.append(z)
    for c in range(n_cap - 1, 0, -1):
        phi = (np.pi / 2) * c / n_cap
        rings_r.append(radius * np.sin(phi))
        rings_z.append(length + radius * np.cos(phi))
    n_rings = len(rings_z)
    V = [np.array([[0.0, 0.0, -radius]])]
    for r, z in zip(rings_r, rings_z):
        V.append(np.column_stack([r * np.cos(theta), r * np.sin(theta), np.full(n_around, z)]))
    V.append(np.array([[0.0, 0.0, length + radius]]))
    V = np.vstack(V)
    bottom = 0
    top = 1 + n_rings * n_around
    j = np.arange(n_around)
    jn = (j + 1) % n_around
    F = [
        np.column_stack([np.full(n_around, bottom), 1 + jn, 1 + j]),
        _ring_strip_faces(n_around, n_rings, 1),
        np.column_stack([1 + (n_rings - 1) * n_around + j, 1 + (n_rings - 1) * n_around + jn,
                         np.full(n_around, top)]),
    ]
    return V, np.vstack(F).astype(np.int64)


def _orient_outward(V, F):
    """Flip faces whose normal points towards the origin-centred mesh centroid."""
    c = V.mean(axis=0)
    n = face_normals(V, F)
    centroid = V[F].mean(axis=1) - c
    flip = np.einsum("ij,ij->i", n, centroid) < 0
    F = F.copy()
    F[flip] = F[flip][:, [0, 2, 1]]
    return F


def icosphere(subdiv=2, radius=1.0):
    """Subdivided icosahedron projected on the sphere of the given radius (centre 0).

    ``subdiv`` = 0 gives the icosahedron (12 vertices, 20 faces); each level splits
    every face 1-to-4 (10*4^s + 2 vertices, 20*4^s faces). Outward normals.
    """
    t = (1.0 + np.sqrt(5.0)) / 2.0
    verts = [
        (-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
        (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
        (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1),
    ]
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]
    V = [np.array(v, dtype=np.float64) / np.linalg.norm(v) for v in verts]
    F = [tuple(f) for f in faces]
    for _ in range(int(subdiv)):
        cache = {}

        def mid(a, b):
            key = (a, b) if a < b else (b, a)
            if key not in cache:
                m = V[a] + V[b]
                V.append(m / np.linalg.norm(m))
                cache[key] = len(V) - 1
            return cache[key]

        nf = []
        for a, b, c in F:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        F = nf
    V = np.array(V) * radius
    F = np.array(F, dtype=np.int64)
    return V, _orient_outward(V, F)


def ellipsoid(subdiv=2, a=2.0, b=1.0, c=1.0):
    """An :func:`icosphere` (radius 1) scaled by (a, b, c) along x, y, z. Outward normals."""
    V, F = icosphere(subdiv, 1.0)
    V = V * np.array([a, b, c], dtype=np.float64)
    return V, F


def two_spheres(subdiv=1, radius=1.0, offset=3.0):
    """Two disjoint icospheres in one mesh: the second is shifted by ``offset`` along x.

    Vertices of the first sphere come first (ids 0..n1-1), then the second's.
    Useful for the "stroke ends on different components" error.
    """
    V1, F1 = icosphere(subdiv, radius)
    V2 = V1 + np.array([offset, 0.0, 0.0])
    V = np.vstack([V1, V2])
    F = np.vstack([F1, F1 + len(V1)]).astype(np.int64)
    return V, F


def load_off(path):
    """Read a triangle OFF file: returns (V float64 (n,3), F int64 (m,3)).

    Accepts the ``OFF`` keyword alone on line 1 or followed by the counts, ``#``
    comments and blank lines. Faces must be triangles (``3 i j k``); anything after
    the three indices on a face line (e.g. a colour) is ignored.
    """
    with open(path, "r") as fh:
        tokens_lines = []
        for line in fh:
            line = line.split("#", 1)[0].strip()
            if line:
                tokens_lines.append(line.split())
    if not tokens_lines or not tokens_lines[0][0].upper().endswith("OFF"):
        raise ValueError(f"{path}: not an OFF file")
    head = tokens_lines[0][1:]
    rest = tokens_lines[1:]
    if not head:
        head, rest = rest[0], rest[1:]
    nv, nf = int(head[0]), int(head[1])
    V = np.array([[float(x) for x in r[:3]] for r in rest[:nv]], dtype=np.float64).reshape(nv, 3)
    F = []
    for r in rest[nv:nv + nf]:
        if int(r[0]) != 3:
            raise ValueError(f"{path}: face with {r[0]} vertices, only triangles supported")
        F.append([int(r[1]), int(r[2]), int(r[3])])
    F = np.array(F, dtype=np.int64).reshape(nf, 3)
    return V, F
