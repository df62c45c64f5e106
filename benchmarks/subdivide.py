"""Meshes for the large-mesh benchmarks (docs/BENCHMARKS.md, docs/VIEWER_LATENCY.md), numpy only.

    python benchmarks/subdivide.py IN.off K OUT.off      # midpoint-subdivide K times
    python benchmarks/subdivide.py IN.off rand OUT.off   # the same mesh in a random order (seed 7)

Subdivision keeps the input vertices first (their ids unchanged) and appends each edge's midpoint
in the order of its sorted end ids; each triangle becomes its 4 (3 corners, then the middle).
IN is an OFF of triangles without comments (PSB's `off/NNN.off`)."""

import sys

import numpy as np


def read_off(path):
    t = open(path).read().split()
    if t[0] != "OFF":
        sys.exit(f"{path}: not an OFF file")
    n, m = int(t[1]), int(t[2])
    v = np.array(t[4:4 + 3 * n], float).reshape(n, 3)
    f = np.array(t[4 + 3 * n:4 + 3 * n + 4 * m], np.int64).reshape(m, 4)
    if (f[:, 0] != 3).any():
        sys.exit(f"{path}: only triangles are supported")
    return v, f[:, 1:]


def write_off(path, v, f):
    with open(path, "w") as out:
        out.write(f"OFF\n{len(v)} {len(f)} 0\n")
        np.savetxt(out, v, fmt="%.17g")
        np.savetxt(out, np.hstack([np.full((len(f), 1), 3), f]), fmt="%d")


def subdivide(v, f):
    e = np.stack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]], 1).reshape(-1, 2)
    edges, inv = np.unique(np.sort(e, 1), axis=0, return_inverse=True)
    ab, bc, ca = (len(v) + inv.reshape(-1, 3)).T
    a, b, c = f.T
    nf = np.stack([np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1),
                   np.stack([c, ca, bc], 1), np.stack([ab, bc, ca], 1)], 1).reshape(-1, 3)
    return np.vstack([v, 0.5 * (v[edges[:, 0]] + v[edges[:, 1]])]), nf


def shuffle(v, f, seed=7):
    rng = np.random.default_rng(seed)
    p = rng.permutation(len(v))  # new vertex i is old vertex p[i]
    inv = np.empty_like(p)
    inv[p] = np.arange(len(p))
    return v[p], inv[f][rng.permutation(len(f))]


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    v, f = read_off(sys.argv[1])
    if sys.argv[2] == "rand":
        v, f = shuffle(v, f)
    else:
        for _ in range(int(sys.argv[2])):
            v, f = subdivide(v, f)
    write_off(sys.argv[3], v, f)
    print(f"{sys.argv[3]}: {len(v)} vertices, {len(f)} faces")


if __name__ == "__main__":
    main()
