#!/usr/bin/env python3
"""Makes a long TUM-layout sequence from a short one by replaying it back and
forth: frames 0..n-1, n-2..0, 1..n-1, ... until --frames frames (or --passes
passes). The camera flies the same place again and again, as a survey that
revisits its area does, so memory and per-frame cost can be measured over
thousands of frames without rendering or recording them.

  scripts/replay_dataset.py IN OUT (--passes K | --frames N)

IN is a TUM-layout folder (rgb.txt, depth.txt, optional groundtruth.txt, or a
seamesh synth output). OUT gets symlinks to IN's image folders, new lists with
stamps advanced by the original frame intervals (so the motion keeps its
speed), and the ground truth of each original frame, interpolated at its stamp.
settings.yaml is copied when IN has one.
"""
import argparse
import bisect
import math
import os
import shutil
import sys


def read_list(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = line.split()
            rows.append((float(parts[0]), parts[1:]))
    return rows


def associate(rgb, depth, max_dt):
    """One-to-one nearest-stamp pairs, like TUM's associate.py."""
    cands = sorted((abs(a[0] - b[0]), i, j) for i, a in enumerate(rgb) for j, b in enumerate(depth)
                   if abs(a[0] - b[0]) < max_dt) if len(rgb) * len(depth) <= 4_000_000 else None
    if cands is None:  # large lists: match each rgb to its nearest depth
        stamps = [d[0] for d in depth]
        pairs = []
        for i, (t, _) in enumerate(rgb):
            k = bisect.bisect_left(stamps, t)
            best = min((j for j in (k - 1, k) if 0 <= j < len(depth)), key=lambda j: abs(stamps[j] - t))
            if abs(stamps[best] - t) < max_dt:
                pairs.append((i, best))
        return pairs
    used_r, used_d, pairs = set(), set(), []
    for _, i, j in cands:
        if i in used_r or j in used_d:
            continue
        used_r.add(i)
        used_d.add(j)
        pairs.append((i, j))
    return sorted(pairs)


def interpolate_pose(gt, t):
    stamps = [g[0] for g in gt]
    k = bisect.bisect_left(stamps, t)
    if k == 0 or k == len(gt):
        g = gt[min(k, len(gt) - 1)]
        return None if abs(g[0] - t) > 0.05 else [float(v) for v in g[1]]
    (t0, a), (t1, b) = gt[k - 1], gt[k]
    if t1 - t0 > 0.1:
        return None
    a, b = [float(v) for v in a], [float(v) for v in b]
    s = (t - t0) / (t1 - t0)
    p = [a[i] + s * (b[i] - a[i]) for i in range(3)]
    qa, qb = a[3:7], b[3:7]
    if sum(x * y for x, y in zip(qa, qb)) < 0:
        qb = [-x for x in qb]
    q = [qa[i] + s * (qb[i] - qa[i]) for i in range(4)]
    n = math.sqrt(sum(x * x for x in q))
    return p + [x / n for x in q]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input")
    ap.add_argument("output")
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--passes", type=int)
    g.add_argument("--frames", type=int)
    ap.add_argument("--max-dt", type=float, default=0.02, help="RGB-depth association window, s")
    a = ap.parse_args()

    src = os.path.abspath(a.input)
    for name in ("rgb.txt", "depth.txt"):
        if not os.path.isfile(os.path.join(src, name)):
            sys.exit(f"{os.path.join(src, name)}: missing (IN must be a TUM-layout folder)")
    rgb = read_list(os.path.join(src, "rgb.txt"))
    depth = read_list(os.path.join(src, "depth.txt"))
    pairs = associate(rgb, depth, a.max_dt)
    n = len(pairs)
    if n < 2:
        sys.exit(f"{src}: fewer than 2 associated RGB-D frames")
    gt_path = os.path.join(src, "groundtruth.txt")
    gt = read_list(gt_path) if os.path.isfile(gt_path) else None

    # The replay order: forward, then back without repeating the end frame.
    total = a.frames if a.frames else a.passes * (n - 1) + 1
    order, k, step = [0], 0, 1
    while len(order) < total:
        if not 0 <= k + step < n:
            step = -step
        k += step
        order.append(k)

    os.makedirs(a.output, exist_ok=True)
    out = os.path.abspath(a.output)
    for folder in sorted({os.path.dirname(r[1][0]) for r in rgb} | {os.path.dirname(d[1][0]) for d in depth}):
        link = os.path.join(out, folder)
        if folder and not os.path.lexists(link):
            os.symlink(os.path.join(src, folder), link)
    if os.path.isfile(os.path.join(src, "settings.yaml")):
        shutil.copy(os.path.join(src, "settings.yaml"), os.path.join(out, "settings.yaml"))

    header = f"# file: replay of '{src}' ({total} frames, back and forth over {n})\n"
    t = rgb[pairs[0][0]][0]
    with open(os.path.join(out, "rgb.txt"), "w") as fr, open(os.path.join(out, "depth.txt"), "w") as fd, \
            open(os.path.join(out, "associations.txt"), "w") as fa, \
            open(os.path.join(out, "groundtruth.txt") if gt else os.devnull, "w") as fg:
        fr.write("# color images\n" + header + "# timestamp filename\n")
        fd.write("# depth maps\n" + header + "# timestamp filename\n")
        fg.write("# ground truth trajectory\n" + header + "# timestamp tx ty tz qx qy qz qw\n")
        prev = None
        for k in order:
            i, j = pairs[k]
            if prev is not None:
                t += abs(rgb[i][0] - rgb[pairs[prev][0]][0])
            prev = k
            td = t + depth[j][0] - rgb[i][0]
            fr.write(f"{t:.6f} {rgb[i][1][0]}\n")
            fd.write(f"{td:.6f} {depth[j][1][0]}\n")
            fa.write(f"{t:.6f} {rgb[i][1][0]} {td:.6f} {depth[j][1][0]}\n")
            if gt:
                p = interpolate_pose(gt, rgb[i][0])
                if p is not None:
                    fg.write(f"{t:.6f} " + " ".join(f"{v:.6f}" for v in p) + "\n")
    print(f"{out}: {total} frames replayed over {n}")


if __name__ == "__main__":
    main()
