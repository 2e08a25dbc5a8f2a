#!/usr/bin/env python3
"""Independent reference for `seamesh eval ate`: a numpy re-statement of evo's
evo_ape pipeline (file_interface.read_tum/kitti, sync.associate_trajectories,
geometry.umeyama_alignment, APE translation part). evo itself cannot be
installed here (no PyPI), so this script is used to cross-check the C++ figures:

    python3 scripts/evo_reference.py EST GT [--align se3|sim3|none] [--max-dt 0.01]

Needs python3-numpy (Debian). Prints the same keys as `seamesh eval ate --json`.
"""
import argparse, json, sys
import numpy as np


def load(path):
    rows = []
    with open(path) as f:
        for line in f:
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            rows.append([float(v) for v in s.replace(",", " ").split()])
    a = np.array(rows)
    if a.shape[1] == 12:  # KITTI
        return None, a[:, [3, 7, 11]]
    return a[:, 0], a[:, 1:4]


def associate(stamps_ref, stamps_est, max_diff):
    # evo: walk the shorter (the second one, est, unless est is strictly longer).
    o_ref, o_est = np.argsort(stamps_ref, kind="stable"), np.argsort(stamps_est, kind="stable")
    sr, se = stamps_ref[o_ref], stamps_est[o_est]
    snd_longer = len(se) > len(sr)
    short, long_ = (sr, se) if snd_longer else (se, sr)
    mi_s, mi_l = [], []
    for i, s in enumerate(short):
        d = np.abs(long_ - s)
        j = int(np.argmin(d))
        if d[j] <= max_diff:
            mi_s.append(i)
            mi_l.append(j)
    if snd_longer:
        return o_ref[mi_s], o_est[mi_l]
    return o_ref[mi_l], o_est[mi_s]


def umeyama(x, y, with_scale):
    m, n = x.shape
    mx, my = x.mean(axis=1), y.mean(axis=1)
    sigma_x = 1.0 / n * (np.linalg.norm(x - mx[:, None]) ** 2)
    cov = np.zeros((m, m))
    for i in range(n):
        cov += np.outer(y[:, i] - my, x[:, i] - mx)
    cov /= n
    u, d, v = np.linalg.svd(cov)
    s = np.eye(m)
    if np.linalg.det(u) * np.linalg.det(v) < 0.0:
        s[m - 1, m - 1] = -1
    r = u.dot(s).dot(v)
    c = 1 / sigma_x * np.trace(np.diag(d).dot(s)) if with_scale else 1.0
    t = my - np.multiply(c, r.dot(mx))
    return r, t, c


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("est"); ap.add_argument("gt")
    ap.add_argument("--align", default="se3"); ap.add_argument("--max-dt", type=float, default=0.01)
    a = ap.parse_args()
    ts_e, p_e = load(a.est)
    ts_r, p_r = load(a.gt)
    if ts_e is None:
        ir, ie = np.arange(len(p_r)), np.arange(len(p_e))
    else:
        ir, ie = associate(ts_r, ts_e, a.max_dt)
    pe, pr = p_e[ie], p_r[ir]
    c = 1.0
    if a.align != "none":
        r, t, c = umeyama(pe.T, pr.T, a.align == "sim3")
        pe = (r.dot((c * pe).T)).T + t
    e = np.linalg.norm(pr - pe, axis=1)
    out = dict(rmse=float(np.sqrt(np.mean(e ** 2))), mean=float(np.mean(e)), median=float(np.median(e)),
               std=float(np.std(e)), min=float(np.min(e)), max=float(np.max(e)), sse=float(np.sum(e ** 2)),
               matched=int(len(e)), scale=float(c))
    json.dump(out, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
