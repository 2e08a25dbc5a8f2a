#!/usr/bin/env python3
# Usage: scripts/preview_fill.py STRIP_PX PNG...  (STRIP_PX: caption strip height to leave out, 0 for none)
# Share of a preview covered by mesh: bounding box of non-background pixels
# (background 36,44,58 RGB; the caption strip at the bottom excluded).
import sys, zlib, struct
def decode(path):
    b = open(path, "rb").read(); pos = 8; idat = b""; w = h = 0
    while pos < len(b):
        n, t = struct.unpack(">I4s", b[pos:pos + 8]); d = b[pos + 8:pos + 8 + n]; pos += 12 + n
        if t == b"IHDR": w, h, depth, ct = struct.unpack(">IIBB", d[:10]); assert depth == 8 and ct == 2
        elif t == b"IDAT": idat += d
    raw = zlib.decompress(idat); stride = 3 * w; rows = []; prev = bytearray(stride); i = 0
    for _ in range(h):
        f = raw[i]; line = bytearray(raw[i + 1:i + 1 + stride]); i += 1 + stride
        for x in range(stride):
            a = line[x - 3] if x >= 3 else 0; up = prev[x]; c = prev[x - 3] if x >= 3 else 0
            if f == 1: line[x] = (line[x] + a) & 255
            elif f == 2: line[x] = (line[x] + up) & 255
            elif f == 3: line[x] = (line[x] + (a + up) // 2) & 255
            elif f == 4:
                p = a + up - c; pa, pb, pc = abs(p - a), abs(p - up), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else up if pb <= pc else c)) & 255
        rows.append(line); prev = line
    return w, h, rows
for path in sys.argv[2:]:
    w, h, rows = decode(path); strip = int(sys.argv[1])
    xs, ys = [], []
    for y in range(h - strip):
        r = rows[y]
        for x in range(w):
            px = r[3 * x:3 * x + 3]
            if abs(px[0] - 36) + abs(px[1] - 44) + abs(px[2] - 58) > 12: xs.append(x); ys.append(y)
    cov = len(xs) / (w * h)
    print(f"{path}: bbox {(max(xs)-min(xs)+1)/w:.2f} x {(max(ys)-min(ys)+1)/h:.2f} of the image, covered {cov:.2f}")
