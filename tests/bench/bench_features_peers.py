#!/usr/bin/env python3
"""Peers of tests/bench/bench_features.cpp, on the same points.

  bench_features_peers.py make OUT.bin N SEED      synthetic forest stand, float64 N x 3
  bench_features_peers.py PEER POINTS.bin K THREADS [REPEAT]

PEER is pgeof (nanoflann kNN + 11 eigen features, float32), small_gicp (k-d tree +
covariances) or open3d (KDTreeFlann + covariances). Times cover the peer's own
neighbour search structure, the k-NN queries and the features/covariances, from a
numpy array already in memory (conversion to the peer's container excluded); the
best of REPEAT runs is reported, with the process's peak resident memory. Threads:
small_gicp takes num_threads; pgeof and Open3D use OpenMP (OMP_NUM_THREADS is set
before they are imported). Prints one JSON line.
"""
import json
import os
import resource
import sys
import time


def make(out, n, seed):
    import numpy as np
    rng = np.random.default_rng(seed)
    size = 100.0
    n_ground, n_under = int(0.35 * n), int(0.15 * n)
    n_trees = 150
    n_stem = int(0.10 * n)
    n_crown = n - n_ground - n_under - n_stem
    terrain = lambda x, y: 2.0 * np.sin(x / 17.0) + 1.5 * np.cos(y / 23.0)
    g = rng.uniform(0, size, (n_ground, 2))
    ground = np.c_[g, terrain(g[:, 0], g[:, 1]) + rng.normal(0, 0.02, n_ground)]
    u = rng.uniform(0, size, (n_under, 2))
    under = np.c_[u, terrain(u[:, 0], u[:, 1]) + rng.uniform(0.2, 1.5, n_under)]
    tx, ty = rng.uniform(3, size - 3, n_trees), rng.uniform(3, size - 3, n_trees)
    th = rng.uniform(15, 30, n_trees)
    t = rng.integers(0, n_trees, n_stem)
    a = rng.uniform(0, 2 * np.pi, n_stem)
    h = rng.uniform(0, 1, n_stem) * th[t] * 0.6
    r = 0.15 + 0.01 * th[t]
    stem = np.c_[tx[t] + r * np.cos(a), ty[t] + r * np.sin(a), terrain(tx[t], ty[t]) + h]
    t = rng.integers(0, n_trees, n_crown)
    d = rng.normal(size=(n_crown, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    cr = 0.25 * th[t]
    rad = cr * rng.uniform(0.7, 1.0, n_crown) ** (1 / 3)
    crown = np.c_[tx[t] + rad * d[:, 0], ty[t] + rad * d[:, 1],
                  terrain(tx[t], ty[t]) + 0.7 * th[t] + 0.6 * rad * d[:, 2]]
    pts = np.vstack([ground, under, stem, crown])
    # scan-like order (1 m strips), as points come from a LAS file, and UTM-sized offset
    order = np.lexsort((pts[:, 0], np.floor(pts[:, 1])))
    pts = pts[order] + np.array([500000.0, 7000000.0, 300.0])
    pts.astype(np.float64).tofile(out)
    print(json.dumps({"points": len(pts), "file": out}))


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run(peer, path, k, threads, repeat):
    os.environ["OMP_NUM_THREADS"] = str(threads)
    import numpy as np
    xyz = np.fromfile(path, dtype=np.float64).reshape(-1, 3)
    xyz = xyz - xyz.min(axis=0)  # local frame: float peers would lose cm at UTM size
    best = float("inf")
    best_cpu = float("inf")
    if peer == "pgeof":
        import pgeof
        x32 = np.ascontiguousarray(xyz, dtype=np.float32)
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            nn, _ = pgeof.knn_search(x32, x32, k)
            nn_ptr = np.arange(0, (len(x32) + 1) * k, k, dtype=np.uint32)
            f = pgeof.compute_features(x32, nn.ravel().astype(np.uint32, copy=False), nn_ptr)
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        extra = {"features": int(f.shape[1])}
    elif peer == "small_gicp":
        import small_gicp
        cloud = small_gicp.PointCloud(xyz)
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            tree = small_gicp.KdTree(cloud, num_threads=threads)
            small_gicp.estimate_covariances(cloud, tree, num_neighbors=k, num_threads=threads)
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        extra = {"features": "covariance"}
    elif peer == "open3d":
        import open3d as o3d
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            pcd.estimate_covariances(o3d.geometry.KDTreeSearchParamKNN(knn=k))
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        extra = {"features": "covariance"}
    else:
        sys.exit(f"unknown peer {peer}")
    print(json.dumps({"impl": peer, "threads": threads, "k": k, "points": len(xyz), "seconds": best,
                      "cpu_seconds": best_cpu, "peak_mb": peak_mb(), **extra}))


if __name__ == "__main__":
    if sys.argv[1] == "make":
        make(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
    else:
        run(sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]) if len(sys.argv) > 5 else 3)
