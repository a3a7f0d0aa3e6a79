#!/usr/bin/env python3
"""Real photos: COLMAP (pycolmap) vs OpenSfM's stored reconstruction vs a sylva model.

Data: SYLVA_DATA_DIR/opensfm_berlin (3 iPhone 4S photos, 3264x2448, and OpenSfM's
reconstruction_example.json). COLMAP: extract_features (CPU SIFT, images downscaled to
--max-image-size), match_exhaustive (with COLMAP's geometric verification),
incremental_mapping (one shared SIMPLE_RADIAL camera, COLMAP's defaults: focal and k
refined) -> camera centres. OpenSfM: centre = -R^T t, R from the angle-axis `rotation`
(Rodrigues). sylva: a COLMAP text model directory (images.txt: qw qx qy qz tx ty tz,
world -> camera), e.g. from `sylva-sfm --images .../opensfm_berlin/images --out DIR`.

Every pair of models is compared after a similarity alignment (Umeyama 1991) of the
first onto the second: centre RMS in the second's units, that RMS divided by the mean
distance between the second's centres (the mean baseline), and the largest rotation
difference after alignment (degrees). With 3 images the similarity (7 parameters) is
fitted to 9 coordinates, so 2 degrees of freedom are left: a small RMS is necessary,
not sufficient; the rotation differences are an independent check.

Usage: sfm_berlin_colmap.py [--data DIR] [--work DIR] [--sylva MODEL_DIR]
                            [--max-image-size 1600] [--threads 2] [--json OUT.json] [--reuse]
"""
import argparse
import json
import os
import shutil
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_sfm_colmap import umeyama  # noqa: E402


def rodrigues(v):
    v = np.asarray(v, float)
    th = np.linalg.norm(v)
    if th < 1e-15:
        return np.eye(3)
    k = v / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def quat_to_R(qw, qx, qy, qz):
    q = np.array([qw, qx, qy, qz], float)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def read_colmap_text_images(model_dir):
    """{name: (R_cam_world, centre)} from a COLMAP text model's images.txt."""
    out = {}
    with open(os.path.join(model_dir, "images.txt")) as f:
        lines = [l for l in f if not l.startswith("#")]
    for i in range(0, len(lines), 2):
        p = lines[i].split()
        if len(p) < 10:
            continue
        R = quat_to_R(*map(float, p[1:5]))
        t = np.array(list(map(float, p[5:8])))
        out[p[9]] = (R, -R.T @ t)
    return out


def read_opensfm(path):
    with open(path) as f:
        rec = json.load(f)[0]
    out = {}
    for name, s in rec["shots"].items():
        R = rodrigues(s["rotation"])
        out[name] = (R, -R.T @ np.asarray(s["translation"], float))
    return out


def project_so3(M):
    U, _, Vt = np.linalg.svd(M)
    S = np.eye(3)
    S[2, 2] = np.sign(np.linalg.det(U @ Vt))
    return U @ S @ Vt


def angle_deg(D):
    return float(np.degrees(np.arccos(np.clip((np.trace(D) - 1) / 2, -1, 1))))


def compare(a, b):
    """Align model a onto model b (common names).

    Similarity from the centres (Umeyama): centre RMS, RMS / mean baseline, largest
    rotation difference after it. Nearly collinear centres (a street walk) leave the
    rotation about their line undetermined, so also: a pose alignment (rotation = the
    chordal mean of R_b,i^T R_a,i, then scale and shift by least squares on the centres),
    and the gauge-free relative rotations R_i R_j^T compared pair by pair.
    """
    names = sorted(set(a) & set(b))
    if len(names) < 3:
        return None
    ca = np.array([a[n][1] for n in names])
    cb = np.array([b[n][1] for n in names])
    s, R, t, rms = umeyama(ca, cb)
    base = np.mean([np.linalg.norm(cb[i] - cb[j]) for i in range(len(names)) for j in range(i + 1, len(names))])
    # R_cam_b = R_a R^T for the camera of a in b's frame
    worst = max(angle_deg((a[n][0] @ R.T) @ b[n][0].T) for n in names)
    sv = np.linalg.svd(cb - cb.mean(0), compute_uv=False)
    # pose alignment
    Rp = project_so3(sum(b[n][0].T @ a[n][0] for n in names))
    qa = (Rp @ (ca - ca.mean(0)).T).T
    qb = cb - cb.mean(0)
    sp = float((qa * qb).sum() / (qa * qa).sum())
    res = qb - sp * qa
    rms_pose = float(np.sqrt((res ** 2).sum(1).mean()))
    worst_pose = max(angle_deg((a[n][0] @ Rp.T) @ b[n][0].T) for n in names)
    rel = max(angle_deg((a[names[i]][0] @ a[names[j]][0].T) @ (b[names[i]][0] @ b[names[j]][0].T).T)
              for i in range(len(names)) for j in range(i + 1, len(names)))
    return dict(images=len(names), rms=rms, baseline=base, relative=rms / base, max_rot_deg=worst, scale=s,
                collinearity=float(sv[1] / sv[0]), pose_rms=rms_pose, pose_relative=rms_pose / base,
                pose_max_rot_deg=worst_pose, relative_rotation_max_deg=rel)


def run_colmap(image_dir, work, max_size, threads):
    import pycolmap
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(os.path.join(work, "sparse"))
    db = os.path.join(work, "database.db")
    t = {}
    t0 = time.perf_counter()
    eo = pycolmap.FeatureExtractionOptions()
    eo.max_image_size = max_size
    eo.num_threads = threads
    eo.use_gpu = False
    ro = pycolmap.ImageReaderOptions()
    ro.camera_model = "SIMPLE_RADIAL"
    pycolmap.extract_features(db, image_dir, camera_mode=pycolmap.CameraMode.SINGLE, reader_options=ro,
                              extraction_options=eo, device=pycolmap.Device.cpu)
    t["extract"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    mo = pycolmap.FeatureMatchingOptions()
    mo.num_threads = threads
    mo.use_gpu = False
    pycolmap.match_exhaustive(db, matching_options=mo, device=pycolmap.Device.cpu)
    t["match"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    opts = pycolmap.IncrementalPipelineOptions()
    opts.num_threads = threads
    opts.random_seed = 1
    recs = pycolmap.incremental_mapping(db, image_dir, os.path.join(work, "sparse"), opts)
    t["map"] = time.perf_counter() - t0
    if not recs:
        return None, t, None
    rec = max(recs.values(), key=lambda r: r.num_reg_images())
    out = {}
    for im in rec.images.values():
        if im.has_pose:
            R = np.asarray(im.cam_from_world().rotation.matrix())
            out[im.name] = (R, np.asarray(im.projection_center()))
    cam = next(iter(rec.cameras.values()))
    info = dict(points=rec.num_points3D(), reproj_px=rec.compute_mean_reprojection_error(), camera=cam.model.name,
                params=[float(x) for x in cam.params])
    return out, t, info


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default=os.environ.get("SYLVA_DATA_DIR", "/work/shared/data") + "/opensfm_berlin")
    ap.add_argument("--work", default="/tmp/sylva_berlin_colmap")
    ap.add_argument("--sylva", default="", help="sylva COLMAP text model directory")
    ap.add_argument("--max-image-size", type=int, default=1600)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", default="")
    ap.add_argument("--reuse", action="store_true", help="reuse the COLMAP model in --work (no new run)")
    a = ap.parse_args()
    try:
        import pycolmap  # noqa: F401
    except ImportError as e:
        print(f"SKIP: pycolmap not importable ({e})")
        return 0
    osfm = read_opensfm(os.path.join(a.data, "reconstruction_example.json"))
    if a.reuse and os.path.exists(os.path.join(a.work, "sparse", "0")):
        import pycolmap
        rec = pycolmap.Reconstruction(os.path.join(a.work, "sparse", "0"))
        colmap = {im.name: (np.asarray(im.cam_from_world().rotation.matrix()), np.asarray(im.projection_center()))
                  for im in rec.images.values() if im.has_pose}
        cam = next(iter(rec.cameras.values()))
        t = dict(extract=0.0, match=0.0, map=0.0)
        info = dict(points=rec.num_points3D(), reproj_px=rec.compute_mean_reprojection_error(), camera=cam.model.name,
                    params=[float(x) for x in cam.params])
    else:
        colmap, t, info = run_colmap(os.path.join(a.data, "images"), a.work, a.max_image_size, a.threads)
    models = {"OpenSfM (stored)": osfm}
    n_img = len([f for f in os.listdir(os.path.join(a.data, "images")) if f.lower().endswith((".jpg", ".png"))])
    print(f"COLMAP: {len(colmap) if colmap else 0} / {n_img} images registered; extract {t['extract']:.1f} s, "
          f"match {t['match']:.1f} s, map {t.get('map', 0):.1f} s (images at most {a.max_image_size} px)")
    if info:
        print(f"COLMAP: {info['points']} points, mean reprojection error {info['reproj_px']:.3f} px, camera {info['camera']} "
              f"{['%.4g' % x for x in info['params']]}")
        models["COLMAP"] = colmap
    if a.sylva:
        sy = read_colmap_text_images(a.sylva)
        # sylva-sfm may name images by file name or by base name without extension
        fixed = {}
        for n, v in sy.items():
            base = os.path.basename(n)
            fixed[base if base in osfm else (base + ".jpg" if base + ".jpg" in osfm else base)] = v
        print(f"sylva: {len(fixed)} / {n_img} images registered ({a.sylva})")
        models["sylva"] = fixed
    rows = []
    keys = list(models)
    print("| model aligned onto | reference | images | centre RMS | mean baseline | RMS / baseline | rot. diff. deg "
          "| pose-aligned RMS / baseline | pose-aligned rot. deg | relative rotations max diff. deg |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    pairs = [("COLMAP", "OpenSfM (stored)"), ("sylva", "COLMAP"), ("sylva", "OpenSfM (stored)")]
    for x, y in pairs:
        if x not in models or y not in models:
            continue
        c = compare(models[x], models[y])
        if c is None:
            print(f"| {x} | {y} | < 3 common images | | | | |")
            continue
        rows.append(dict(model=x, reference=y, **c))
        print(f"| {x} | {y} | {c['images']} | {c['rms']:.4g} | {c['baseline']:.4g} | {c['relative']:.2e} | {c['max_rot_deg']:.3f} "
              f"| {c['pose_relative']:.2e} | {c['pose_max_rot_deg']:.3f} | {c['relative_rotation_max_deg']:.3f} |")
    for r in rows:
        print(f"{r['model']} vs {r['reference']}: centres' second / largest singular value {r['collinearity']:.3f} "
              f"(near 0: nearly collinear, the centre-only similarity leaves a rotation about that line free)")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dict(times=t, colmap=info, rows=rows), f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
