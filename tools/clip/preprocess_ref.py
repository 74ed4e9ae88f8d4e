#!/usr/bin/python3
"""Reference of SAGE's CLIP preprocessing (components/clip/preprocess.cc), numpy only.

Algorithm (both implementations): the crop rectangle (x, y, w, h) of the frame (from
clip::grid_crop: CropMode center = the largest centred square, squash = the whole frame) is
resampled to R x R with separable antialiased bicubic filtering, PIL's "resize with box":
  scale = w / R,  s = max(scale, 1),  support = 2 s
  output column i: centre c = x + (i + 0.5) scale; taps j in
    [max(0, floor(c - support + 0.5)), min(W, floor(c + support + 0.5)));
  weight(j) = cubic((j + 0.5 - c) / s) with Keys' a = -0.5, normalised to sum 1
  (taps are clipped to the FRAME, not the crop; rows likewise with y, h, H).
Values stay float (no uint8 rounding between the passes, unlike PIL on 8-bit images), then
v / 255 is normalised with CLIP's mean / std per channel, output CHW, RGB order.

CLI (used by components/clip/preprocess_test.cc):
  preprocess_ref.py --in FRAME.u8 --width W --height H --encoding rgb8|bgr8
                    (--crop X,Y,W,H | --mode center|squash) --resolution R --out OUT.f32
FRAME.u8 is tightly packed HxWx3 bytes; OUT.f32 is 3xRxR little-endian float32.
"""

import argparse
import math
import sys
from typing import Tuple

import numpy as np

MEAN = (0.48145466, 0.4578275, 0.40821073)
STD = (0.26862954, 0.26130258, 0.27577711)
CUBIC_A = -0.5


def grid_crop(width: int, height: int, mode: str) -> Tuple[float, float, float, float]:
    """Mirror of clip::grid_crop (encoder.cc): offsets rounded half away from zero."""
    if mode == "squash":
        return (0.0, 0.0, float(width), float(height))
    if mode != "center":
        raise ValueError(f"crop mode must be center or squash, got {mode!r}")
    side = float(min(width, height))
    return (float(math.floor((width - side) / 2.0 + 0.5)),
            float(math.floor((height - side) / 2.0 + 0.5)), side, side)


def cubic(x: np.ndarray) -> np.ndarray:
    a = CUBIC_A
    x = np.abs(x)
    return np.where(x < 1.0, ((a + 2.0) * x - (a + 3.0)) * x * x + 1.0,
                    np.where(x < 2.0, (((x - 5.0) * x + 8.0) * x - 4.0) * a, 0.0))


def weights(in_size: int, start: float, length: float, out_size: int) -> np.ndarray:
    """[out_size, in_size] resampling matrix (rows sum to 1)."""
    scale = length / out_size
    s = max(scale, 1.0)
    support = 2.0 * s
    m = np.zeros((out_size, in_size), dtype=np.float64)
    for i in range(out_size):
        c = start + (i + 0.5) * scale
        lo = max(0, int(math.floor(c - support + 0.5)))
        hi = min(in_size, int(math.floor(c + support + 0.5)))
        j = np.arange(lo, hi)
        w = cubic((j + 0.5 - c) / s)
        total = w.sum()
        if hi <= lo or total == 0.0:
            raise ValueError(f"output {i}: no input taps (crop outside the frame?)")
        m[i, lo:hi] = w / total
    return m


def preprocess(frame: np.ndarray, crop: Tuple[float, float, float, float], resolution: int,
               bgr: bool = False) -> np.ndarray:
    """frame [H, W, 3] uint8 -> [3, R, R] float32 CLIP-normalised."""
    h, w, _ = frame.shape
    x0, y0, cw, ch = crop
    wx = weights(w, x0, cw, resolution)
    wy = weights(h, y0, ch, resolution)
    img = frame.astype(np.float64)
    if bgr:
        img = img[:, :, ::-1]
    out = np.empty((3, resolution, resolution), dtype=np.float64)
    for c in range(3):
        out[c] = wy @ img[:, :, c] @ wx.T
        out[c] = (out[c] / 255.0 - MEAN[c]) / STD[c]
    return out.astype(np.float32)


def main(argv) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--in", dest="inp", required=True)
    p.add_argument("--width", type=int, required=True)
    p.add_argument("--height", type=int, required=True)
    p.add_argument("--encoding", choices=["rgb8", "bgr8"], default="rgb8")
    p.add_argument("--crop", default=None, help="X,Y,W,H in frame pixels")
    p.add_argument("--mode", choices=["center", "squash"], default=None)
    p.add_argument("--resolution", type=int, default=224)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    frame = np.fromfile(a.inp, dtype=np.uint8)
    if frame.size != a.width * a.height * 3:
        print(f"preprocess_ref: {a.inp} has {frame.size} bytes, expected "
              f"{a.width * a.height * 3}", file=sys.stderr)
        return 1
    frame = frame.reshape(a.height, a.width, 3)
    if a.crop:
        crop = tuple(float(v) for v in a.crop.split(","))
        if len(crop) != 4:
            print("preprocess_ref: --crop needs X,Y,W,H", file=sys.stderr)
            return 1
    else:
        crop = grid_crop(a.width, a.height, a.mode or "center")
    out = preprocess(frame, crop, a.resolution, bgr=a.encoding == "bgr8")
    out.astype("<f4").tofile(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
