#!/usr/bin/env python3
"""COLMAP's incremental mapper (pycolmap) on the tracks of bench_sfm, side by side with sylva.

Input: a directory written by `bench_sfm SIDE OVERLAP DIR`: OBS.csv (track,image,x,y;
pixels, origin at the centre of the top-left pixel), CAMERA.json (OpenCV-style Brown
intrinsics), TRUTH.csv (image,x,y,z true camera centres) and sylva_result.json.

COLMAP database: one OPENCV camera with the known intrinsics (COLMAP's pixel origin is
the corner of the top-left pixel, so keypoints and the principal point get +0.5 px), one
image per image id (name = the id), its observations as keypoints, and for every image
pair sharing tracks the shared observations as matches and as the inlier matches of a
CALIBRATED two-view geometry (the tracks are the verified matches; COLMAP re-estimates
the initial pair's geometry itself). Then pycolmap.incremental_mapping with the
intrinsics fixed (no focal / principal point / extra parameter refinement), timed:
total, per registered image, and the final stage (from the last next-image callback to
the return: COLMAP's closing global bundle adjustment and output), then one
pycolmap.bundle_adjustment of the final model (intrinsics fixed), timed. Camera centres
vs truth after a similarity (Umeyama 1991).

Usage: bench_sfm_colmap.py DIR [--threads 2] [--json OUT.json]
Prints one table: sylva (from DIR/sylva_result.json) and COLMAP.
"""
import argparse
import csv
import json
import os
import shutil
import sys
import time

import numpy as np


def umeyama(src, dst):
    """Similarity dst ~ s R src + t (Umeyama 1991); returns (s, R, t, rms)."""
    src = np.asarray(src, float)
    dst = np.asarray(dst, float)
    ms, md = src.mean(0), dst.mean(0)
    a, b = src - ms, dst - md
    cov = b.T @ a / len(src)
    U, D, Vt = np.linalg.svd(cov)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1
    R = U @ S @ Vt
    var = (a ** 2).sum() / len(src)
    s = np.trace(np.diag(D) @ S) / var
    t = md - s * R @ ms
    res = dst - (s * (R @ src.T).T + t)
    return s, R, t, float(np.sqrt((res ** 2).sum(1).mean()))


def load_tracks(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return data[:, 0].astype(np.int64), data[:, 1].astype(np.int64), data[:, 2:4].astype(np.float64)


def build_database(db_path, tracks, images, xy, cam, pycolmap):
    if os.path.exists(db_path):
        os.remove(db_path)
    db = pycolmap.Database.open(db_path)
    k3 = float(cam.get("k3", 0.0))
    if k3 == 0.0:
        model = "OPENCV"
        params = [cam["fx"], cam["fy"], cam["cx"] + 0.5, cam["cy"] + 0.5, cam["k1"], cam["k2"], cam["p1"], cam["p2"]]
    else:
        model = "FULL_OPENCV"
        params = [cam["fx"], cam["fy"], cam["cx"] + 0.5, cam["cy"] + 0.5, cam["k1"], cam["k2"], cam["p1"], cam["p2"],
                  k3, 0.0, 0.0, 0.0]
    camera = pycolmap.Camera(model=model, width=int(cam["width"]), height=int(cam["height"]), params=params)
    camera.has_prior_focal_length = True
    camera_id = db.write_camera(camera)
    camera.camera_id = camera_id
    # one trivial rig + frame per image (COLMAP >= 3.12 data model)
    rig = pycolmap.Rig()
    rig.add_ref_sensor(camera.sensor_id)
    rig_id = db.write_rig(rig)
    ids = np.unique(images)
    colmap_id = {}
    kp_index = {}  # (image, track) -> keypoint index
    order = np.lexsort((tracks, images))
    tracks, images, xy = tracks[order], images[order], xy[order]
    starts = np.searchsorted(images, ids)
    ends = np.searchsorted(images, ids, side="right")
    per_image_tracks = {}
    for img, a, b in zip(ids, starts, ends):
        im = pycolmap.Image(name=str(int(img)), camera_id=camera_id)
        iid = db.write_image(im)
        colmap_id[int(img)] = iid
        frame = pycolmap.Frame()
        frame.rig_id = rig_id
        frame.add_data_id(pycolmap.data_t(pycolmap.sensor_t(pycolmap.SensorType.CAMERA, camera_id), iid))
        db.write_frame(frame)
        db.write_keypoints(iid, (xy[a:b] + 0.5).astype(np.float32))
        per_image_tracks[int(img)] = tracks[a:b]
    # pairs sharing tracks
    by_track = {}
    for img, a, b in zip(ids, starts, ends):
        for k, t in enumerate(tracks[a:b]):
            by_track.setdefault(int(t), []).append((int(img), k))
    pairs = {}
    for obs in by_track.values():
        for i in range(len(obs)):
            for j in range(i + 1, len(obs)):
                (ia, ka), (ib, kb) = obs[i], obs[j]
                if colmap_id[ia] > colmap_id[ib]:
                    (ia, ka), (ib, kb) = (ib, kb), (ia, ka)
                pairs.setdefault((ia, ib), []).append((ka, kb))
    n_matches = 0
    for (ia, ib), m in pairs.items():
        m = np.asarray(m, dtype=np.uint32)
        db.write_matches(colmap_id[ia], colmap_id[ib], m)
        g = pycolmap.TwoViewGeometry()
        g.config = pycolmap.TwoViewGeometryConfiguration.CALIBRATED
        g.inlier_matches = m
        db.write_two_view_geometry(colmap_id[ia], colmap_id[ib], g)
        n_matches += len(m)
    db.close()
    return colmap_id, len(pairs), n_matches


def centres_of(rec):
    out = {}
    for iid, im in rec.images.items():
        if not im.has_pose:
            continue
        out[im.name] = np.asarray(im.projection_center())
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", default="")
    ap.add_argument("--min-inliers", type=int, default=0,
                    help="COLMAP mapper abs_pose_min_num_inliers (default: COLMAP's, 30; sylva's is 15)")
    a = ap.parse_args()
    try:
        import pycolmap
    except ImportError as e:
        print(f"SKIP: pycolmap not importable ({e})")
        return 0
    d = a.dir
    tracks, images, xy = load_tracks(os.path.join(d, "OBS.csv"))
    with open(os.path.join(d, "CAMERA.json")) as f:
        cam = json.load(f)
    truth = {}
    with open(os.path.join(d, "TRUTH.csv")) as f:
        for row in csv.DictReader(f):
            truth[row["image"]] = np.array([float(row["x"]), float(row["y"]), float(row["z"])])
    counts = np.bincount(images - images.min())
    registrable = int((counts >= 15).sum())

    work = os.path.join(d, "colmap")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(os.path.join(work, "sparse"))
    db_path = os.path.join(work, "database.db")
    t0 = time.perf_counter()
    _, n_pairs, n_matches = build_database(db_path, tracks, images, xy, cam, pycolmap)
    t_db = time.perf_counter() - t0

    opts = pycolmap.IncrementalPipelineOptions()
    opts.ba_refine_focal_length = False
    opts.ba_refine_principal_point = False
    opts.ba_refine_extra_params = False
    opts.extract_colors = False
    opts.multiple_models = False
    opts.num_threads = a.threads
    opts.random_seed = 1
    if a.min_inliers > 0:
        opts.mapper.abs_pose_min_num_inliers = a.min_inliers
    last = [None]

    def next_image():
        last[0] = time.perf_counter()

    pycolmap.set_random_seed(1) if hasattr(pycolmap, "set_random_seed") else None
    t0 = time.perf_counter()
    recs = pycolmap.incremental_mapping(db_path, work, os.path.join(work, "sparse"), opts, next_image_callback=next_image)
    t_map = time.perf_counter() - t0
    t_end = time.perf_counter()
    final_stage = (t_end - last[0]) if last[0] is not None else float("nan")
    if not recs:
        print("COLMAP: no reconstruction")
        return 1
    rec = max(recs.values(), key=lambda r: r.num_reg_images())
    nreg = rec.num_reg_images()

    bo = pycolmap.BundleAdjustmentOptions()
    for name in ("refine_focal_length", "refine_principal_point", "refine_extra_params"):
        if hasattr(bo, name):
            setattr(bo, name, False)
    if hasattr(bo, "solver_options"):
        bo.solver_options.num_threads = a.threads
    cfg_note = ""
    t0 = time.perf_counter()
    try:
        pycolmap.bundle_adjustment(rec, bo)
    except Exception as e:  # API differences between pycolmap versions
        cfg_note = f" (bundle_adjustment failed: {e})"
    t_ba = time.perf_counter() - t0

    c = centres_of(rec)
    names = [n for n in c if n in truth]
    _, _, _, rms = umeyama([c[n] for n in names], [truth[n] for n in names])
    colmap = dict(mapper=f"COLMAP {pycolmap.__version__} (pycolmap)" + (f", min inliers {a.min_inliers}" if a.min_inliers else ""), registrable=registrable, registered=nreg,
                  points=rec.num_points3D(), seconds=t_map, seconds_per_registered_image=t_map / nreg,
                  final_stage_seconds=final_stage, rerun_ba_seconds=t_ba, centre_rms_m=rms,
                  reprojection_mean_px=rec.compute_mean_reprojection_error(), database_seconds=t_db, pairs=n_pairs,
                  matches=n_matches, threads=a.threads)
    sylva = None
    sp = os.path.join(d, "sylva_result.json")
    if os.path.exists(sp):
        with open(sp) as f:
            sylva = json.load(f)
    print(f"block: {len(np.unique(images))} images ({registrable} with >= 15 observations), {len(np.unique(tracks))} tracks, "
          f"{len(tracks)} observations; COLMAP database {n_pairs} pairs, {n_matches} matches ({t_db:.1f} s to write)")
    hdr = ("mapper", "registered", "points", "total s", "s / reg. image", "final stage s", "BA re-run s",
           "mean reproj. px", "centre RMS m")
    print("| " + " | ".join(hdr) + " |")
    print("|" + "---|" * len(hdr))
    for r in ([sylva] if sylva else []) + [colmap]:
        mapper = r["mapper"]
        print(f"| {mapper} | {int(r['registered'])} / {int(r['registrable'])} | {int(r['points'])} | {r['seconds']:.2f} | "
              f"{r['seconds_per_registered_image']:.3f} | {r['final_stage_seconds']:.2f} | {r['rerun_ba_seconds']:.2f} | "
              f"{r.get('reprojection_mean_px', float('nan')):.3f} | {r['centre_rms_m']:.3f} |")
    if cfg_note:
        print(cfg_note)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"sylva": sylva, "colmap": colmap}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
