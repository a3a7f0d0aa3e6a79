#!/usr/bin/env python3
"""laspy+lazrs peer of bench_laz: decode FILE.laz with laspy's lazrs backend, single
threaded (LazBackend.Lazrs) and parallel over chunks (LazBackend.LazrsParallel, its
thread count from RAYON_NUM_THREADS), best of REPEATS, one JSON line each."""
import json
import os
import sys
import time

import laspy
import numpy as np


def report(op, n, seconds, nbytes):
    print(json.dumps({"tool": "laspy %s + lazrs" % laspy.__version__, "op": op, "points": int(n),
                      "seconds": round(seconds, 4), "mpts_per_s": round(n / seconds / 1e6, 2),
                      "mb_per_s": round(nbytes / seconds / 1e6, 1)}), flush=True)


def main():
    path = sys.argv[1]
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    size = os.path.getsize(path)
    for backend, op in ((laspy.LazBackend.Lazrs, "decode 1 thread"),
                        (laspy.LazBackend.LazrsParallel, "decode %s threads" % os.environ.get("RAYON_NUM_THREADS", "?"))):
        best, n = 1e30, 0
        for _ in range(repeats):
            t0 = time.perf_counter()
            las = laspy.read(path, laz_backend=backend)
            xyz = np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)  # scaled doubles, as sylva gives
            best = min(best, time.perf_counter() - t0)
            n = len(las.points)
        report(op, n, best, size)


if __name__ == "__main__":
    main()
