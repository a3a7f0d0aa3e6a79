#!/usr/bin/env python3
"""Independent bundle-adjustment solver for the BAL and libmv benchmark problems.

Written here from the models stated in ../shared/data/ba_bal/README.md and
../shared/data/ba_libmv/README.md (no code taken from Ceres, sylva or elsewhere):
scipy.optimize.least_squares, method 'trf' with a sparse analytic Jacobian
(its sparsity pattern given explicitly), x_scale='jac', LSMR inner solver.

Cost convention: 1/2 * sum(residual^2), residuals in pixels, unit weights -- the
same as Ceres' and sylva's ba::solve_bal / ba::solve_libmv, so the numbers can be
compared directly.

BAL model (README): camera = Rodrigues w (3), t (3), f, k1, k2;
    P = R(w) X + t;  p = -P_xy / P_z;  r = 1 + k1 |p|^2 + k2 |p|^4;  pred = f r p.
libmv model (README): x_cam = R X + t, (x, y) = x_cam_xy / z, Brown distortion
    rc = 1 + k1 r2 + k2 r2^2 + k3 r2^3,
    xd = x rc + 2 p1 x y + p2 (r2 + 2 x^2),  yd = y rc + 2 p2 x y + p1 (r2 + 2 y^2),
    pixel = f (xd, yd) + (cx, cy);
  refined: every camera's R (rotation vector), t and every point; the shared
  intrinsics are held (as in sylva's solve_libmv: the files are a camera-motion
  refinement step).

Rotation-vector derivative: Gallego & Yezzi (2015), "A compact formula for the
derivative of a 3-D rotation in exponential coordinates", J. Math. Imaging Vis.
51, eq. (9):  d(R X)/dw = -R [X]x (w w^T + (R^T - I)[w]x) / |w|^2.

usage: bench_bal_scipy.py bal FILE [--max-nfev N] [--check]
       bench_bal_scipy.py libmv FILE [--max-nfev N] [--check]
Prints one line 'scipy-trf <kind> initial_cost=... final_cost=... iterations=...
seconds=...' (and the Jacobian check with --check).
"""
import argparse
import sys
import time

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.optimize import least_squares


# ---------------------------------------------------------------- rotations
def skew(v):
    """[v]x for an (n, 3) array -> (n, 3, 3)."""
    z = np.zeros(len(v))
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], -1),
                     np.stack([v[:, 2], z, -v[:, 0]], -1),
                     np.stack([-v[:, 1], v[:, 0], z], -1)], 1)


def rodrigues(w):
    """Rotation matrices (n, 3, 3) from rotation vectors (n, 3)."""
    th = np.linalg.norm(w, axis=1)
    small = th < 1e-12
    ths = np.where(small, 1.0, th)
    k = w / ths[:, None]
    K = skew(k)
    s = np.where(small, 0.0, np.sin(th))[:, None, None]
    c = np.where(small, 0.0, 1.0 - np.cos(th))[:, None, None]
    R = np.eye(3)[None] + s * K + c * (K @ K)
    # first order for tiny angles
    R[small] = np.eye(3)[None] + skew(w[small])
    return R


def d_rotate_dw(R, w, X):
    """d(R X)/dw, (n, 3, 3) (Gallego & Yezzi 2015, eq. 9); first order near w = 0."""
    n2 = np.einsum("ij,ij->i", w, w)
    out = np.empty((len(w), 3, 3))
    small = n2 < 1e-20
    big = ~small
    if big.any():
        Rb, wb, Xb = R[big], w[big], X[big]
        M = np.einsum("ni,nj->nij", wb, wb) + (np.transpose(Rb, (0, 2, 1)) - np.eye(3)[None]) @ skew(wb)
        out[big] = -(Rb @ skew(Xb) @ M) / n2[big][:, None, None]
    if small.any():
        out[small] = -skew(X[small])
    return out


# ---------------------------------------------------------------- readers
def read_bal(path):
    with open(path) as f:
        tok = f.read().split()
    nc, npnt, nobs = int(tok[0]), int(tok[1]), int(tok[2])
    obs = np.array(tok[3:3 + 4 * nobs], dtype=float).reshape(nobs, 4)
    off = 3 + 4 * nobs
    cams = np.array(tok[off:off + 9 * nc], dtype=float).reshape(nc, 9)
    off += 9 * nc
    pts = np.array(tok[off:off + 3 * npnt], dtype=float).reshape(npnt, 3)
    return obs[:, 0].astype(int), obs[:, 1].astype(int), obs[:, 2:4], cams, pts


def read_libmv(path):
    lines = [l for l in open(path) if l.strip() and not l.startswith("#")]
    if lines[0].strip() != "P":
        sys.exit(f"{path}: only pixel-space ('P') problems are supported")
    intr = np.array(lines[1].split(), dtype=float)
    i = 2
    nc = int(lines[i]); i += 1
    images, Rs, ts = [], [], []
    for _ in range(nc):
        v = lines[i].split(); i += 1
        images.append(int(v[0]))
        Rs.append(np.array(v[1:10], dtype=float).reshape(3, 3))  # row-major in the text
        ts.append(np.array(v[10:13], dtype=float))
    npnt = int(lines[i]); i += 1
    tracks, pts = [], []
    for _ in range(npnt):
        v = lines[i].split(); i += 1
        tracks.append(int(v[0]))
        pts.append(np.array(v[1:4], dtype=float))
    nm = int(lines[i]); i += 1
    m = np.array([lines[i + k].split() for k in range(nm)], dtype=float)
    cam_of = {im: k for k, im in enumerate(images)}
    pt_of = {tr: k for k, tr in enumerate(tracks)}
    ci = np.array([cam_of[int(a)] for a in m[:, 0]])
    pi = np.array([pt_of[int(a)] for a in m[:, 1]])
    return intr, np.array(Rs), np.array(ts), np.array(pts), ci, pi, m[:, 2:4]


def rotvec_from_matrix(R):
    from scipy.spatial.transform import Rotation
    # orthonormalise first (float32 text values): nearest rotation by SVD
    U, _, Vt = np.linalg.svd(R)
    D = np.ones((len(R), 3)); D[:, 2] = np.sign(np.linalg.det(U @ Vt))
    Rn = U @ (D[:, :, None] * Vt)
    return Rotation.from_matrix(Rn).as_rotvec()


# ---------------------------------------------------------------- problems
class Problem:
    """Residual + sparse Jacobian over x = [cameras (nc * cp), points (np * 3)]."""

    def __init__(self, ci, pi, xy, nc, npnt, cp):
        self.ci, self.pi, self.xy, self.nc, self.np, self.cp = ci, pi, xy, nc, npnt, cp
        n = len(ci)
        rows = np.repeat(np.arange(2 * n), cp + 3)
        cc = ci[:, None] * cp + np.arange(cp)[None]
        pc = nc * cp + pi[:, None] * 3 + np.arange(3)[None]
        cols1 = np.concatenate([cc, pc], 1)  # (n, cp + 3)
        cols = np.repeat(cols1, 2, axis=0).reshape(-1)
        self.rows, self.cols = rows, cols
        self.shape = (2 * n, nc * cp + npnt * 3)
        self.sparsity = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=self.shape)

    def residual(self, x):
        return (self.project(x) - self.xy).reshape(-1)

    def blocks(self, x):
        """Per-observation Jacobian blocks (camera, point) of the subclass' project()."""
        _, Jc, Jp = self.project(x, True)
        return Jc, Jp

    def split(self, x):
        return x[:self.nc * self.cp].reshape(self.nc, self.cp), x[self.nc * self.cp:].reshape(self.np, 3)

    def jac(self, x):
        Jc, Jp = self.blocks(x)  # (n, 2, cp), (n, 2, 3)
        vals = np.concatenate([Jc, Jp], 2).reshape(-1)
        return sp.csr_matrix((vals, (self.rows, self.cols)), shape=self.shape)


class Bal(Problem):
    def __init__(self, path):
        ci, pi, xy, cams, pts = read_bal(path)
        super().__init__(ci, pi, xy, len(cams), len(pts), 9)
        self.x0 = np.concatenate([cams.reshape(-1), pts.reshape(-1)])

    def project(self, x, want_jac=False):
        cams, pts = self.split(x)
        c = cams[self.ci]
        X = pts[self.pi]
        w, t, f, k1, k2 = c[:, 0:3], c[:, 3:6], c[:, 6], c[:, 7], c[:, 8]
        R = rodrigues(w)
        P = np.einsum("nij,nj->ni", R, X) + t
        p = -P[:, :2] / P[:, 2:3]
        n2 = np.einsum("ij,ij->i", p, p)
        r = 1.0 + k1 * n2 + k2 * n2 * n2
        pred = (f * r)[:, None] * p
        if not want_jac:
            return pred
        # d pred / d p  (2x2)
        drdn = k1 + 2.0 * k2 * n2
        dpred_dp = (f * r)[:, None, None] * np.eye(2)[None] + (2.0 * f * drdn)[:, None, None] * np.einsum("ni,nj->nij", p, p)
        # d p / d P (2x3)
        iz = 1.0 / P[:, 2]
        dp_dP = np.zeros((len(P), 2, 3))
        dp_dP[:, 0, 0] = -iz
        dp_dP[:, 1, 1] = -iz
        dp_dP[:, 0, 2] = P[:, 0] * iz * iz
        dp_dP[:, 1, 2] = P[:, 1] * iz * iz
        A = dpred_dp @ dp_dP  # d pred / d P
        Jc = np.empty((len(P), 2, 9))
        Jc[:, :, 0:3] = A @ d_rotate_dw(R, w, X)
        Jc[:, :, 3:6] = A
        Jc[:, :, 6] = r[:, None] * p
        Jc[:, :, 7] = (f * n2)[:, None] * p
        Jc[:, :, 8] = (f * n2 * n2)[:, None] * p
        Jp = A @ R
        return pred, Jc, Jp


class Libmv(Problem):
    def __init__(self, path):
        intr, Rs, ts, pts, ci, pi, xy = read_libmv(path)
        super().__init__(ci, pi, xy, len(Rs), len(pts), 6)
        self.intr = intr
        self.x0 = np.concatenate([np.concatenate([rotvec_from_matrix(Rs), ts], 1).reshape(-1), pts.reshape(-1)])

    def project(self, x, want_jac=False):
        cams, pts = self.split(x)
        c = cams[self.ci]
        X = pts[self.pi]
        w, t = c[:, 0:3], c[:, 3:6]
        f, cx, cy, k1, k2, k3, p1, p2 = self.intr
        R = rodrigues(w)
        P = np.einsum("nij,nj->ni", R, X) + t
        iz = 1.0 / P[:, 2]
        x_, y_ = P[:, 0] * iz, P[:, 1] * iz
        r2 = x_ * x_ + y_ * y_
        rc = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        xd = x_ * rc + 2.0 * p1 * x_ * y_ + p2 * (r2 + 2.0 * x_ * x_)
        yd = y_ * rc + 2.0 * p2 * x_ * y_ + p1 * (r2 + 2.0 * y_ * y_)
        pred = np.stack([f * xd + cx, f * yd + cy], 1)
        if not want_jac:
            return pred
        drc = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r2 * r2
        D = np.empty((len(P), 2, 2))
        D[:, 0, 0] = rc + 2.0 * x_ * x_ * drc + 2.0 * p1 * y_ + 6.0 * p2 * x_
        D[:, 0, 1] = 2.0 * x_ * y_ * drc + 2.0 * p1 * x_ + 2.0 * p2 * y_
        D[:, 1, 0] = 2.0 * x_ * y_ * drc + 2.0 * p2 * y_ + 2.0 * p1 * x_
        D[:, 1, 1] = rc + 2.0 * y_ * y_ * drc + 2.0 * p2 * x_ + 6.0 * p1 * y_
        dn_dP = np.zeros((len(P), 2, 3))
        dn_dP[:, 0, 0] = iz
        dn_dP[:, 1, 1] = iz
        dn_dP[:, 0, 2] = -x_ * iz
        dn_dP[:, 1, 2] = -y_ * iz
        A = f * (D @ dn_dP)
        Jc = np.empty((len(P), 2, 6))
        Jc[:, :, 0:3] = A @ d_rotate_dw(R, w, X)
        Jc[:, :, 3:6] = A
        Jp = A @ R
        return pred, Jc, Jp


def schur_lm(prob, x0, max_iter=200, tol=1e-12):
    """A second independent minimiser: Levenberg-Marquardt on the normal equations with
    the points eliminated (Schur complement; Brown 1958, Triggs et al. 2000 sec. 6.1),
    Marquardt diagonal damping, Nielsen's damping update. Dense reduced camera system
    (numpy), 3x3 point blocks inverted in batch. Returns (x, iterations)."""
    n, cp, nc, npnt = len(prob.ci), prob.cp, prob.nc, prob.np
    ci, pi = prob.ci, prob.pi
    order = np.argsort(pi, kind="stable")
    # all pairs of observations of the same point (a, b), for the reduced system
    counts = np.bincount(pi, minlength=npnt)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pa, pb = [], []
    for j in range(npnt):
        idx = order[starts[j]:starts[j] + counts[j]]
        a, b = np.meshgrid(idx, idx, indexing="ij")
        pa.append(a.ravel()); pb.append(b.ravel())
    pa, pb = np.concatenate(pa), np.concatenate(pb)
    def gsum(idx, vals, m):
        """Sum rows of vals (n, ...) into m groups by idx (fast np.add.at)."""
        flat = vals.reshape(len(idx), -1)
        out = np.empty((m, flat.shape[1]))
        for k in range(flat.shape[1]):
            out[:, k] = np.bincount(idx, weights=flat[:, k], minlength=m)
        return out.reshape((m,) + vals.shape[1:])

    rows = (ci[pa][:, None, None] * cp + np.arange(cp)[None, :, None]) * np.ones((1, 1, cp), dtype=np.int64)
    cols = (ci[pb][:, None, None] * cp + np.arange(cp)[None, None, :]) * np.ones((1, cp, 1), dtype=np.int64)
    rows, cols = rows.ravel(), cols.ravel()
    x = x0.copy()
    r = prob.residual(x)
    cost = 0.5 * float(r @ r)
    lam, nu = 1e-4, 2.0
    it = 0
    for it in range(1, max_iter + 1):
        _, Jc, Jp = prob.project(x, True)
        rr = r.reshape(n, 2)
        U = gsum(ci, np.einsum("nki,nkj->nij", Jc, Jc), nc)
        V = gsum(pi, np.einsum("nki,nkj->nij", Jp, Jp), npnt)
        W = np.einsum("nki,nkj->nij", Jc, Jp)  # per observation, cp x 3
        gc = gsum(ci, np.einsum("nki,nk->ni", Jc, rr), nc)
        gp = gsum(pi, np.einsum("nki,nk->ni", Jp, rr), npnt)
        while True:
            Us = U + lam * np.einsum("nii->ni", U)[:, :, None] * np.eye(cp)[None]
            Vs = V + lam * np.einsum("nii->ni", V)[:, :, None] * np.eye(3)[None] + 1e-12 * np.eye(3)[None]
            Vi = np.linalg.inv(Vs)
            WV = np.einsum("nij,njk->nik", W, Vi[pi])  # W_a V^-1 per observation
            blk = np.einsum("nik,nlk->nil", WV[pa], W[pb])  # W_a V^-1 W_b^T
            S = -sp.coo_matrix((blk.ravel(), (rows, cols)), shape=(nc * cp, nc * cp)).toarray()
            for i in range(nc):
                S[i * cp:(i + 1) * cp, i * cp:(i + 1) * cp] += Us[i]
            Vg = np.einsum("nij,nj->ni", Vi, gp)  # V^-1 gp per point
            rhs = -gc + gsum(ci, np.einsum("nij,nj->ni", W, Vg[pi]), nc)
            try:
                dc = np.linalg.solve(S, rhs.ravel()).reshape(nc, cp)
            except np.linalg.LinAlgError:
                lam *= nu; nu *= 2; continue
            t = gsum(pi, np.einsum("nij,ni->nj", W, dc[ci]), npnt)
            dp = -np.einsum("nij,nj->ni", Vi, gp + t)
            dx = np.concatenate([dc.ravel(), dp.ravel()])
            xn = x + dx
            rn = prob.residual(xn)
            cn = 0.5 * float(rn @ rn)
            # predicted decrease of the damped model
            pred = -float(np.concatenate([gc.ravel(), gp.ravel()]) @ dx) * 0.5 + 0.5 * lam * (
                float(np.einsum("ni,ni->", np.einsum("nii->ni", U) * dc, dc)) + float(np.einsum("ni,ni->", np.einsum("nii->ni", V) * dp, dp)))
            if cn < cost:
                rho = (cost - cn) / max(pred, 1e-300)
                done = (cost - cn) <= tol * cost or np.linalg.norm(dx) <= tol * (np.linalg.norm(x) + tol)
                x, r, cost = xn, rn, cn
                lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                break
            lam *= nu
            nu *= 2.0
            if lam > 1e16:
                return x, it
        if done:
            break
    return x, it


def check_jacobian(prob, x, samples=40, seed=1):
    """Max relative difference of the analytic Jacobian vs central differences."""
    rng = np.random.default_rng(seed)
    J = prob.jac(x).tocsc()
    worst = 0.0
    for j in rng.choice(prob.shape[1], size=min(samples, prob.shape[1]), replace=False):
        h = 1e-6 * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        fd = (prob.residual(xp) - prob.residual(xm)) / (2 * h)
        an = J[:, j].toarray().ravel()
        worst = max(worst, np.max(np.abs(fd - an)) / max(1e-12, np.max(np.abs(an))))
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kind", choices=["bal", "libmv"])
    ap.add_argument("file")
    ap.add_argument("--max-nfev", type=int, default=500)
    ap.add_argument("--tol", type=float, default=1e-12, help="ftol = xtol = gtol")
    ap.add_argument("--check", action="store_true", help="check the analytic Jacobian against central differences")
    ap.add_argument("--method", choices=["trf", "schur-lm"], default="trf",
                    help="trf: scipy least_squares (default); schur-lm: the Schur-complement LM written here")
    a = ap.parse_args()
    prob = Bal(a.file) if a.kind == "bal" else Libmv(a.file)
    if a.check:
        print(f"jacobian check ({a.kind}): max relative difference vs central differences {check_jacobian(prob, prob.x0):.2e}")
    r0 = prob.residual(prob.x0)
    c0 = 0.5 * float(r0 @ r0)
    t0 = time.perf_counter()
    if a.method == "trf":
        res = least_squares(prob.residual, prob.x0, jac=prob.jac, jac_sparsity=prob.sparsity, method="trf", x_scale="jac",
                            tr_solver="lsmr", ftol=a.tol, xtol=a.tol, gtol=a.tol, max_nfev=a.max_nfev)
        xs, nfev, njev, status = res.x, res.nfev, res.njev, res.status
    else:
        xs, nfev = schur_lm(prob, prob.x0, max_iter=a.max_nfev, tol=a.tol)
        njev, status = nfev, 0
    sec = time.perf_counter() - t0
    r1 = prob.residual(xs)
    c1 = 0.5 * float(r1 @ r1)
    rms0 = np.sqrt(2 * c0 / len(r0))
    rms1 = np.sqrt(2 * c1 / len(r1))
    print(f"{'scipy-trf' if a.method == 'trf' else 'numpy-schur-lm'} {a.kind} {a.file}: residuals={len(r0)} parameters={len(prob.x0)} initial_cost={c0:.10e} final_cost={c1:.10e} "
          f"rms_px={rms0:.6f}->{rms1:.6f} iterations={nfev} njev={njev} status={status} seconds={sec:.2f} "
          f"scipy={scipy.__version__}")


if __name__ == "__main__":
    main()
