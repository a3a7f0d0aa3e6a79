#!/usr/bin/env python3
"""Peers of bench_compare: Open3D's compute_point_cloud_distance and py4dgeo's C2C
and M3C2 on the same data files (written by `bench_compare gen`), timed the same way
(from points in memory to distances, k-d tree builds included), and compared with
sylva's distances (DIR/sylva_*.f64).

usage: bench_compare_peers.py p2p DIR THREADS
       bench_compare_peers.py m3c2 DIR THREADS NORMAL_RADIUS CYL_RADIUS HALF_LENGTH
Prints one JSON line per peer.
"""
import json
import os
import sys
import time

import numpy as np


def load(path):
    return np.fromfile(path, dtype="<f8").reshape(-1, 3)


def compare(ours, theirs):
    ok = np.isfinite(ours) & np.isfinite(theirs)
    d = np.abs(ours[ok] - theirs[ok])
    return {"compared": int(ok.sum()), "max_abs_diff": float(d.max()) if d.size else None,
            "median_abs_diff": float(np.median(d)) if d.size else None,
            "nan_only_ours": int((~np.isfinite(ours) & np.isfinite(theirs)).sum()),
            "nan_only_theirs": int((np.isfinite(ours) & ~np.isfinite(theirs)).sum())}


def main():
    mode, d, threads = sys.argv[1], sys.argv[2], int(sys.argv[3])
    import py4dgeo
    py4dgeo.set_num_threads(threads)
    ref, tst = load(os.path.join(d, "reference.f64")), load(os.path.join(d, "tested.f64"))
    if mode == "p2p":
        ours = np.fromfile(os.path.join(d, "sylva_p2p.f64"), dtype="<f8")
        import open3d as o3d
        a = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(tst))
        b = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(ref))
        t0, c0 = time.perf_counter(), time.process_time()
        dist = np.asarray(a.compute_point_cloud_distance(b))
        s, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(json.dumps({"peer": "open3d " + o3d.__version__, "method": "p2p", "seconds": round(s, 3), "cpu_seconds": round(cpu, 3),
                          "threads": threads, **compare(ours, dist)}), flush=True)
        del a, b, dist
        t0, c0 = time.perf_counter(), time.process_time()
        e_tst, e_ref = py4dgeo.Epoch(tst), py4dgeo.Epoch(ref)
        dist = py4dgeo.C2C(epochs=(e_tst, e_ref)).run()
        s, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(json.dumps({"peer": "py4dgeo " + py4dgeo.__version__ + " C2C", "method": "p2p", "seconds": round(s, 3), "cpu_seconds": round(cpu, 3),
                          "threads": threads, **compare(ours, np.asarray(dist))}), flush=True)
    elif mode == "m3c2":
        nr, cr, hl = float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
        cores = load(os.path.join(d, "cores.f64"))
        ours = np.fromfile(os.path.join(d, "sylva_m3c2.f64"), dtype="<f8")
        t0, c0 = time.perf_counter(), time.process_time()
        e1, e2 = py4dgeo.Epoch(ref), py4dgeo.Epoch(tst)
        m = py4dgeo.M3C2(epochs=(e1, e2), corepoints=cores, normal_radii=[nr], cyl_radius=cr,
                         max_distance=hl, orientation_vector=np.array([0.0, 0.0, 1.0]))
        dist, unc = m.run()
        s, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(json.dumps({"peer": "py4dgeo " + py4dgeo.__version__ + " M3C2", "method": "m3c2",
                          "seconds": round(s, 3), "cpu_seconds": round(cpu, 3), "threads": threads, "cores": int(cores.shape[0]),
                          **compare(ours, np.asarray(dist))}), flush=True)
    else:
        sys.exit("unknown mode " + mode)


if __name__ == "__main__":
    main()
