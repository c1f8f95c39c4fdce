"""Reading the images the tests compare, with the standard library only: PNG (`clraster render`
writes 8-bit RGB colour, 16-bit grey or RGB passes) and PAM (examples/render_scene writes RGBA).
As a script:
    python3 image_files.py A B [C ...]   exits 0 when every image has A's size and RGB pixels."""

import struct
import sys
import zlib


CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # PNG colour type -> channels (grey, RGB, grey+alpha, RGBA)


def read_png(path):
    """(width, height, channels, bit depth, bytes of the rows top first) of a non-interlaced,
    8- or 16-bit grey, RGB or RGBA PNG (16-bit samples stay big-endian, as in the file)."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG file")
    pos, idat, width = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth not in (8, 16) or colour not in CHANNELS or interlace != 0:
                raise ValueError(f"{path}: expected an 8- or 16-bit grey, RGB or RGBA PNG without interlacing")
            channels = CHANNELS[colour]
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    raw = zlib.decompress(idat)
    bpp = channels * depth // 8
    stride = width * bpp
    out = bytearray(stride * height)
    prev = bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out[y * stride:(y + 1) * stride] = line
        prev = line
    return width, height, channels, depth, bytes(out)


def rgb8(width, height, channels, data):
    """RGB bytes of 8-bit RGB or RGBA pixels."""
    if channels == 3:
        return data
    out = bytearray(width * height * 3)
    for i in range(3):
        out[i::3] = data[i::channels]
    return bytes(out)


def read_png_rgb8(path):
    width, height, channels, depth, data = read_png(path)
    if channels not in (3, 4) or depth != 8:
        raise ValueError(f"{path}: expected 8-bit RGB or RGBA")
    return width, height, rgb8(width, height, channels, data)


def read_pam_rgb8(path):
    data = open(path, "rb").read()
    end = data.index(b"ENDHDR\n") + len(b"ENDHDR\n")
    fields = dict(line.split(" ", 1) for line in data[:end].decode().splitlines()[1:-1])
    if fields.get("DEPTH") != "4" or fields.get("MAXVAL") != "255":
        raise ValueError(f"{path}: expected an RGBA PAM with MAXVAL 255")
    width, height = int(fields["WIDTH"]), int(fields["HEIGHT"])
    return width, height, rgb8(width, height, 4, data[end:])


def read_rgb8(path):
    return read_pam_rgb8(path) if path.endswith(".pam") else read_png_rgb8(path)


if __name__ == "__main__":
    want = read_rgb8(sys.argv[1])
    status = 0
    for other in sys.argv[2:]:
        got = read_rgb8(other)
        if got[:2] != want[:2]:
            print(f"{other}: {got[0]}x{got[1]}, {sys.argv[1]} is {want[0]}x{want[1]}")
            status = 1
        elif got[2] != want[2]:
            differing = sum(1 for i in range(0, len(want[2]), 3) if got[2][i:i + 3] != want[2][i:i + 3])
            print(f"{other}: {differing} pixels differ from {sys.argv[1]}")
            status = 1
        else:
            print(f"{other}: the same {want[0]}x{want[1]} pixels as {sys.argv[1]}")
    sys.exit(status)
