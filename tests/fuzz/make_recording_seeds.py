"""Writes the recording fuzzer's seed corpus (hal/camera/recording_fuzz.cc): small valid segment
files (docs/recording.md, written here field by field) in every pixel format the reader takes,
a padded stride, NV12, an MJPEG and a PNG frame, a torn last record, a corrupted record the
reader must resynchronise past, and the fixture recording's header with its first record cut to
a small PNG of the same scene. Usage: /usr/bin/python3 make_recording_seeds.py DIR"""
import os
import struct
import sys
import zlib

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "..", "fixtures", "recordings", "test-views.dfrec", "00000000.dfseg")


def crc(data: bytes) -> int:
    return zlib.crc32(data) & 0xFFFFFFFF


def fourcc(name: str) -> int:
    return struct.unpack("<I", name.encode("ascii"))[0]


def segment_header(index: int, created_ns: int = 1_797_000_000_000_000_000) -> bytes:
    h = b"DFGAPREC" + struct.pack("<IIqI", 1, index, created_ns, 0)
    return h + struct.pack("<I", crc(h))


def record(seq: int, t_ns: int, w: int, h: int, fmt: str, stride: int, payload: bytes) -> bytes:
    head = b"DFFR" + struct.pack("<IQqqIIIIIII", 64, seq, t_ns, t_ns - 1000, w, h, fourcc(fmt), stride, len(payload),
                                 crc(payload), 0)
    return head + struct.pack("<I", crc(head)) + payload


def raw(w: int, h: int, stride: int, rows: int, seed: int) -> bytes:
    rng = np.random.default_rng(seed)
    return rng.integers(0, 256, size=stride * rows, dtype=np.uint8).tobytes()


def picture(w: int, h: int) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 255 // max(w - 1, 1), y * 255 // max(h - 1, 1), (x + y) % 256], axis=-1).astype(np.uint8)


def encoded(ext: str, image: np.ndarray, *params: int) -> bytes:
    ok, buf = cv2.imencode(ext, image, list(params))
    assert ok
    return buf.tobytes()


def main(out: str) -> None:
    os.makedirs(out, exist_ok=True)
    seg = segment_header(0)
    w, h = 8, 4
    seeds = {
        "yuyv": seg + b"".join(record(i, 1_000_000 * i, w, h, "YUYV", 2 * w, raw(w, h, 2 * w, h, i)) for i in range(3)),
        "uyvy-padded": seg + record(0, 0, w, h, "UYVY", 2 * w + 4, raw(w, h, 2 * w + 4, h, 5)),
        "nv12": seg + record(0, 5, w, h, "NV12", w, raw(w, h, w, h + h // 2, 6))
        + record(1, 6, w, h, "NV12", w, raw(w, h, w, h + h // 2, 7)),
        "nv12-padded": seg + record(0, 0, w, h, "NV12", w + 8, raw(w, h, w + 8, h + h // 2, 8)),
        "rgb3": seg + record(0, 0, w, h, "RGB3", 3 * w, raw(w, h, 3 * w, h, 9)),
        "bgr3-padded": seg + record(0, 0, 3, 2, "BGR3", 12, raw(3, 2, 12, 2, 10)),
        "mjpeg": segment_header(7) + record(0, 0, 16, 8, "MJPG", 0, encoded(".jpg", picture(16, 8), cv2.IMWRITE_JPEG_QUALITY, 50))
        + record(1, 33_000_000, 16, 8, "MJPG", 0, encoded(".jpg", picture(16, 8)[:, ::-1].copy())),
        "jpeg-fourcc": seg + record(0, 0, 8, 8, "JPEG", 0, encoded(".jpg", picture(8, 8))),
        "png": seg + record(0, 0, 6, 5, "PNG ", 0, encoded(".png", picture(6, 5))),
        # The last record of a recorder killed mid-write: its payload is cut short.
        "torn": seg + record(0, 0, w, h, "YUYV", 2 * w, raw(w, h, 2 * w, h, 11))
        + record(1, 1, w, h, "YUYV", 2 * w, raw(w, h, 2 * w, h, 12))[:80],
        # A flipped byte in the middle record's header: the reader skips to the third.
        "resync": None,
        # Frames of another size than the first are dropped from the index.
        "mixed": seg + record(0, 0, w, h, "YUYV", 2 * w, raw(w, h, 2 * w, h, 13))
        + record(1, 1, 4, 2, "YUYV", 8, raw(4, 2, 8, 2, 14)) + record(2, 2, w, h, "RGB3", 3 * w, raw(w, h, 3 * w, h, 15)),
    }
    middle = bytearray(record(1, 1, w, h, "YUYV", 2 * w, raw(w, h, 2 * w, h, 17)))
    middle[33] ^= 0x40
    seeds["resync"] = (seg + record(0, 0, w, h, "YUYV", 2 * w, raw(w, h, 2 * w, h, 16)) + bytes(middle)
                       + record(2, 2, w, h, "YUYV", 2 * w, raw(w, h, 2 * w, h, 18)))
    # The fixture's own segment header, then its first frame's scene as a small PNG frame.
    with open(FIXTURE, "rb") as f:
        fixture_header = f.read(32)
        f.seek(32 + 64)
        first = f.read(struct.unpack("<I", open(FIXTURE, "rb").read()[32 + 48:32 + 52])[0])
    scene = cv2.imdecode(np.frombuffer(first, np.uint8), cv2.IMREAD_COLOR)
    small = cv2.resize(scene, (16, 16), interpolation=cv2.INTER_AREA)
    seeds["fixture-first-frame"] = fixture_header + record(0, 0, 16, 16, "PNG ", 0, encoded(".png", small))
    for name, data in seeds.items():
        with open(os.path.join(out, name + ".dfseg"), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main(sys.argv[1])
