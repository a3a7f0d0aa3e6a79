#!/usr/bin/env python3
"""Independent check of sylva's eigen features with numpy (LAPACK eigh).

Usage: numpy_features.py DIR
DIR holds, written by tests/features/test_numpy_agreement.cpp:
  points.bin   float64 N x 3 (the coordinates as given to sylva)
  offsets.bin  int64 N + 1 (compressed neighbour rows)
  indices.bin  uint32 (neighbour indices)
  features.bin float64 N x F (sylva's values)
  names.txt    F column names, one per line; then a line "cylinder" or "sphere"
Prints one line per compared column: "<name> <max abs difference> <rows compared>".
Definitions follow Weinmann et al. (2015); normals are oriented n_z >= 0 like sylva.
"""
import sys
import numpy as np

d = sys.argv[1]
pts = np.fromfile(f"{d}/points.bin", dtype=np.float64).reshape(-1, 3)
off = np.fromfile(f"{d}/offsets.bin", dtype=np.int64)
idx = np.fromfile(f"{d}/indices.bin", dtype=np.uint32).astype(np.int64)
lines = open(f"{d}/names.txt").read().split()
mode = lines[-1]
names = lines[:-1]
feat = np.fromfile(f"{d}/features.bin", dtype=np.float64).reshape(len(pts), len(names))
n = len(pts)

out = {k: np.zeros(n) for k in names}
valid = np.zeros(n, dtype=bool)
cond = np.zeros(n)  # (lambda2 - lambda3) / lambda1: how well the normal is defined
counts = np.diff(off)
# rows of equal length are computed together (vectorised eigh)
for m in np.unique(counts):
    rows = np.nonzero(counts == m)[0]
    if m == 0:
        continue
    sel = off[rows][:, None] + np.arange(m)[None, :]
    nb = pts[idx[sel]]                       # R x m x 3
    rel = nb - pts[rows][:, None, :]
    dd = rel[:, :, :2] if mode == "cylinder" else rel
    out["point_count"][rows] = m
    out["radius"][rows] = np.sqrt((dd ** 2).sum(axis=2).max(axis=1))
    z = nb[:, :, 2]
    out["z_range"][rows] = z.max(axis=1) - z.min(axis=1)
    out["z_std"][rows] = z.std(axis=1)
    out["z_above_min"][rows] = pts[rows, 2] - z.min(axis=1)
    out["z_below_max"][rows] = z.max(axis=1) - pts[rows, 2]
    if m < 3:
        continue
    c = nb - nb.mean(axis=1, keepdims=True)
    C = np.einsum("rki,rkj->rij", c, c) / m  # normalised by N
    w, v = np.linalg.eigh(C)                 # ascending
    w = np.maximum(w, 0.0)
    l3, l2, l1 = w[:, 0], w[:, 1], w[:, 2]
    ok = l1 > 0
    s = l1 + l2 + l3
    s[~ok] = 1.0
    e1, e2, e3 = l1 / s, l2 / s, l3 / s
    e1s = np.where(ok, e1, 1.0)
    nrm = v[:, :, 0].copy()
    flip = (nrm[:, 2] < 0) | ((nrm[:, 2] == 0) & ((nrm[:, 1] < 0) | ((nrm[:, 1] == 0) & (nrm[:, 0] < 0))))
    nrm[flip] *= -1
    xlogx = lambda x: np.where(x > 0, x * np.log(np.where(x > 0, x, 1.0)), 0.0)
    vals = dict(linearity=(e1 - e2) / e1s, planarity=(e2 - e3) / e1s, scattering=e3 / e1s,
                omnivariance=np.cbrt(e1 * e2 * e3), anisotropy=(e1 - e3) / e1s,
                eigentropy=-(xlogx(e1) + xlogx(e2) + xlogx(e3)), sum=l1 + l2 + l3,
                change_of_curvature=e3 / (e1 + e2 + e3), verticality=1 - np.abs(nrm[:, 2]),
                normal_x=nrm[:, 0], normal_y=nrm[:, 1], normal_z=nrm[:, 2], lambda1=l1, lambda2=l2, lambda3=l3)
    good = rows[ok]
    for k, val in vals.items():
        if k in out:
            out[k][good] = val[ok]
    valid[good] = True
    cond[good] = ((l2 - l3) / np.where(ok, l1, 1.0))[ok]

for j, name in enumerate(names):
    if name == "density":
        continue  # a function of radius and point_count, both compared
    rows = valid.copy() if name in ("linearity", "planarity", "scattering", "omnivariance", "anisotropy",
                                    "eigentropy", "sum", "change_of_curvature", "verticality", "normal_x",
                                    "normal_y", "normal_z", "lambda1", "lambda2", "lambda3") else np.ones(n, bool)
    if name.startswith("normal_") or name == "verticality":
        # the normal is defined to ~1e-16 / cond: compare where it is defined to 1e-8
        rows &= cond > 1e-8
    diff = np.abs(feat[rows, j] - out[name][rows])
    print(name, f"{diff.max() if diff.size else 0.0:.3e}", int(rows.sum()))
print("valid_rows", int(valid.sum()), n)
