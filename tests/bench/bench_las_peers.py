#!/usr/bin/env python3
"""laspy peer of bench_las: read FILE.las (laspy.read, all dimensions decoded) and
write it again (LasData.write), one JSON line each, same keys as bench_las."""
import json
import os
import sys
import time

import laspy
import numpy as np


def report(op, n, seconds, nbytes):
    print(json.dumps({"tool": "laspy " + laspy.__version__, "op": op, "points": int(n),
                      "seconds": round(seconds, 4), "mpts_per_s": round(n / seconds / 1e6, 2),
                      "mb_per_s": round(nbytes / seconds / 1e6, 1)}), flush=True)


def main():
    path = sys.argv[1]
    size = os.path.getsize(path)
    t0 = time.perf_counter()
    las = laspy.read(path)
    # touch every standard dimension so lazily decoded views are materialised
    total = 0.0
    for name in las.point_format.dimension_names:
        total += float(np.asarray(las[name])[-1])
    xyz = np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)  # scaled doubles, as sylva gives
    report("read", len(las.points), time.perf_counter() - t0, size)
    out = path + ".laspy.las"
    t0 = time.perf_counter()
    las.write(out)
    report("write", len(las.points), time.perf_counter() - t0, os.path.getsize(out))
    os.remove(out)


if __name__ == "__main__":
    main()
