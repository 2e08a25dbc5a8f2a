"""Prints pixel values of a PNG (8-bit RGB/grey or 16-bit grey), without
numpy or PIL: `png_pixel.py FILE X Y [X Y ...]` -> one line per pixel, the
channel values separated by spaces. `png_pixel.py FILE --count-nonzero`
prints the number of pixels with any non-zero channel."""
import struct
import sys
import zlib


def read_png(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path + ": not a PNG"
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert interlace == 0, "interlaced PNG"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    bpp = channels * depth // 8
    stride = w * bpp
    raw = zlib.decompress(idat)
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    step = depth // 8

    def pixel(x, y):
        line = rows[y]
        vals = []
        for ch in range(channels):
            o = x * bpp + ch * step
            vals.append(line[o] << 8 | line[o + 1] if step == 2 else line[o])
        return vals

    return w, h, pixel


w, h, pixel = read_png(sys.argv[1])
if sys.argv[2] == "--count-nonzero":
    print(sum(1 for y in range(h) for x in range(w) if any(pixel(x, y))))
else:
    args = [int(v) for v in sys.argv[2:]]
    for i in range(0, len(args), 2):
        print(" ".join(str(v) for v in pixel(args[i], args[i + 1])))
