#!/usr/bin/env python3
"""Peers of bench_filter on the same LAS file: the cloth simulation filter (PyPI
`cloth-simulation-filter`, Zhang et al. 2016). Prints lines in bench_filter's format:
wall seconds (best of REPEAT), CPU seconds of that run, points/s, errors vs the
simulator's truth (extra-bytes field truth_class, 1 = ground)."""
import os, sys, time
import numpy as np
import laspy

path = sys.argv[1]
repeat = int(os.environ.get("REPEAT", "3"))
las = laspy.read(path)
xyz = np.vstack([las.x, las.y, las.z]).T.astype(np.float64)
xyz -= xyz.min(axis=0)  # CSF works in float internally; keep the numbers small
truth = np.asarray(las["truth_class"]) == 1
n = len(xyz)

def errors(ground):
    t1 = np.sum(truth & ~ground) / max(1, truth.sum()) * 100
    t2 = np.sum(~truth & ground) / max(1, (~truth).sum()) * 100
    tot = np.sum(truth != ground) / n * 100
    return t1, t2, tot

def row(name, wall, cpu, ground):
    t1, t2, tot = errors(ground)
    print("%-34s %9.3f %9.3f %12.0f %8.2f %8.2f %8.2f" % (name, wall, cpu, n / wall, t1, t2, tot))

try:
    import CSF
except ImportError:
    print("%-34s skipped: pip install cloth-simulation-filter" % "CSF")
    sys.exit(0)

for resolution in (0.5, 1.0):
    best = None
    for _ in range(repeat):
        csf = CSF.CSF()
        csf.params.bSloopSmooth = False
        csf.params.cloth_resolution = resolution
        csf.params.rigidness = 2
        csf.params.class_threshold = 0.5
        csf.setPointCloud(xyz)
        g, ng = CSF.VecInt(), CSF.VecInt()
        sys.stdout.flush()
        saved = os.dup(1)  # CSF prints its progress on stdout
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        try:
            w0, c0 = time.perf_counter(), time.process_time()
            csf.do_filtering(g, ng, exportCloth=False)
            w, c = time.perf_counter() - w0, time.process_time() - c0
        finally:
            os.dup2(saved, 1)
            os.close(devnull)
            os.close(saved)
        if best is None or w < best[0]:
            ground = np.zeros(n, bool)
            ground[np.asarray(g, dtype=np.int64)] = True
            best = (w, c, ground)
    row("CSF (cloth %.1f m, rigidness 2)" % resolution, best[0], best[1], best[2])
