#!/usr/bin/env python3
"""Peers of bench_knn: k-d tree build + k nearest neighbours of EVERY point of the
same float32 cloud (the .npy that bench_knn wrote), on 1 and 2 threads.

  bench_knn_peers.py CLOUD.npy [--k 20] [--threads 1,2] [--repeat 3] [--sylva RESULTS.txt]

Peers (pip: small-gicp, pgeof, open3d, numpy):
  small_gicp  KdTree(points, num_threads) + batch_knn_search(points, k, num_threads)
  pgeof       knn_search(data, query, k): builds its nanoflann tree and queries with a
              taskflow pool of hardware_concurrency threads that cannot be set from
              Python, so "1 thread" pins the process to one CPU (sched_setaffinity)
  open3d      KDTreeFlann(cloud) + search_knn_vector_3d per point, a Python loop (the
              API answers one query per call); 2 threads = two Python threads on
              halves of the points (the GIL may serialise them: that is measured too)

Each (peer, threads) runs in a fresh process, best of --repeat. Prints
`RESULT <peer> <threads> <build_s> <query_s> <total_s> <mean_kth_sq_dist> <cpu_s>`
lines (cpu_s: CPU seconds of all the process's threads, less inflated than wall time
by other load on a shared machine) and,
with --sylva (bench_knn's output), one side-by-side table. Build time is "-" where a
peer does not separate it (pgeof).
"""
import argparse
import os
import subprocess
import sys
import time

PEERS = ["small_gicp", "pgeof", "open3d"]


def worker(peer, threads, path, k, repeat):
    if threads == 1 and peer == "pgeof":
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    import numpy as np

    pts = np.load(path)
    assert pts.dtype == np.float32 and pts.ndim == 2 and pts.shape[1] == 3
    pts64 = pts.astype(np.float64)
    best = None
    for _ in range(repeat):
        c0 = time.process_time()
        if peer == "small_gicp":
            import small_gicp

            t0 = time.perf_counter()
            tree = small_gicp.KdTree(pts64, num_threads=threads)
            t1 = time.perf_counter()
            _, d = tree.batch_knn_search(pts64, k, num_threads=threads)
            t2 = time.perf_counter()
            kth = float(np.mean(d[:, k - 1]))
        elif peer == "pgeof":
            import pgeof

            t0 = time.perf_counter()
            t1 = None
            _, d = pgeof.knn_search(pts, pts, k)
            t2 = time.perf_counter()
            kth = float(np.mean(d[:, k - 1].astype(np.float64)))
        elif peer == "open3d":
            import open3d as o3d
            from concurrent.futures import ThreadPoolExecutor

            t0 = time.perf_counter()
            cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts64))
            tree = o3d.geometry.KDTreeFlann(cloud)
            t1 = time.perf_counter()
            n = len(pts64)

            def run(lo, hi):
                s = 0.0
                search = tree.search_knn_vector_3d
                for i in range(lo, hi):
                    _, _, dist = search(pts64[i], k)
                    s += dist[k - 1]
                return s

            if threads <= 1:
                total = run(0, n)
            else:
                step = (n + threads - 1) // threads
                with ThreadPoolExecutor(threads) as ex:
                    parts = [ex.submit(run, lo, min(n, lo + step)) for lo in range(0, n, step)]
                    total = sum(p.result() for p in parts)
            t2 = time.perf_counter()
            kth = total / n
        else:
            raise SystemExit(f"unknown peer {peer}")
        cpu = time.process_time() - c0
        build = (t1 - t0) if t1 is not None else None
        query = (t2 - t1) if t1 is not None else None
        row = (build, query, t2 - t0, kth, cpu)
        if best is None or row[2] < best[2]:
            best = row
    b, q, t, kth, cpu = best
    fmt = lambda v: "-" if v is None else f"{v:.4f}"
    print(f"RESULT {peer} {threads} {fmt(b)} {fmt(q)} {t:.4f} {kth:.9g} {cpu:.4f}", flush=True)


def parse_results(text):
    rows = []
    for line in text.splitlines():
        if line.startswith("RESULT "):
            f = line.split()
            cpu = float(f[7]) if len(f) > 7 else float("nan")
            rows.append((f[1], int(f[2]), f[3], f[4], float(f[5]), float(f[6]), cpu))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("npy")
    ap.add_argument("--k", type=int, default=20)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--peers", default=",".join(PEERS))
    ap.add_argument("--sylva", help="bench_knn output to merge into the table")
    ap.add_argument("--worker", nargs=2, metavar=("PEER", "THREADS"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        worker(a.worker[0], int(a.worker[1]), a.npy, a.k, a.repeat)
        return
    rows = []
    if a.sylva:
        with open(a.sylva) as f:
            rows += parse_results(f.read())
    for peer in a.peers.split(","):
        for th in [int(t) for t in a.threads.split(",")]:
            cmd = [sys.executable, __file__, a.npy, "--k", str(a.k), "--repeat", str(a.repeat), "--worker", peer, str(th)]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                print(f"{peer} ({th} threads) failed: {r.stderr.strip().splitlines()[-1:]} ", file=sys.stderr)
                continue
            sys.stdout.write(r.stdout)
            rows += parse_results(r.stdout)
    if not rows:
        return
    ref = next((r for r in rows if r[0] == "sylva"), rows[0])
    print()
    print(f"kNN benchmark: build + k={a.k} for every point of {a.npy} (best of {a.repeat})")
    print(f"{'library':<11} {'threads':>7} {'build_s':>9} {'query_s':>9} {'total_s':>9} {'vs sylva':>9} {'cpu_s':>8} {'mean kth d2':>12}")
    for lib, th, b, q, t, kth, cpu in sorted(rows, key=lambda r: (r[1], r[4])):
        sy = next((r for r in rows if r[0] == "sylva" and r[1] == th), None)
        rel = f"{t / sy[4]:.2f}x" if sy else "-"
        agree = "" if abs(kth - ref[5]) <= 1e-4 * abs(ref[5]) else "  (differs!)"
        print(f"{lib:<11} {th:>7} {b:>9} {q:>9} {t:>9.3f} {rel:>9} {cpu:>8.2f} {kth:>12.6g}{agree}")


if __name__ == "__main__":
    main()
