#!/usr/bin/python3
"""PyTorch baseline of sage-bench-clip: the same TorchScript module, called from Python.

usage: /usr/bin/python3 tools/clip/bench_torch.py MODEL.pt [--images N] [--texts N]
           [--threads T] [--blas-threads B] [--warmup W] [--frame WxH] [--crop-mode M]

Measures, one input at a time (batch 1), wall clock per call after W warm-up calls:
  image: encode_image_dense on a preprocessed [1,3,R,R] tensor
  frame: a WxH rgb8 frame as a uint8 tensor -> crop (clip grid_crop) -> antialiased bicubic
         F.interpolate -> CLIP normalisation -> encode_image_dense (torch's own pipeline)
  text:  encode_text on a [1,77] token tensor
Threads: torch.set_num_threads(T); OpenBLAS via openblas_set_num_threads(B) from the
libopenblas.so.0 that torch already loaded (B = 0 leaves it). Prints one JSON object.
"""

import argparse
import ctypes
import json
import statistics
import sys
import time

import torch
import torch.nn.functional as F

MEAN = (0.48145466, 0.4578275, 0.40821073)
STD = (0.26862954, 0.26130258, 0.27577711)


def set_blas_threads(n: int) -> str:
    try:
        lib = ctypes.CDLL("libopenblas.so.0", mode=ctypes.RTLD_GLOBAL)
    except OSError:
        return "not openblas (libopenblas.so.0 not found)"
    if n > 0:
        lib.openblas_set_num_threads(ctypes.c_int(n))
    return f"openblas, {lib.openblas_get_num_threads()} threads"


def timed(fn, n: int, warmup: int):
    for _ in range(warmup):
        fn()
    ms = []
    t_all = time.perf_counter()
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ms.append((time.perf_counter() - t0) * 1e3)
    total = time.perf_counter() - t_all
    return {"p50_ms": statistics.median(ms), "mean_ms": statistics.fmean(ms),
            "per_s": n / total, "n": n}


def main(argv) -> int:
    p = argparse.ArgumentParser(description="PyTorch timing of a SAGE CLIP module")
    p.add_argument("model")
    p.add_argument("--images", type=int, default=20)
    p.add_argument("--texts", type=int, default=20)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--blas-threads", type=int, default=2)
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--frame", default="640x480")
    p.add_argument("--crop-mode", choices=["center", "squash"], default="center")
    a = p.parse_args(argv)
    torch.set_num_threads(max(1, a.threads))
    blas = set_blas_threads(a.blas_threads)
    m = torch.jit.load(a.model, map_location="cpu").eval()
    r = int(m.input_resolution)
    fw, fh = (int(v) for v in a.frame.split("x"))
    g = torch.Generator().manual_seed(0)
    img = torch.randn(1, 3, r, r, generator=g)
    frame = torch.randint(0, 256, (fh, fw, 3), dtype=torch.uint8, generator=g)
    tok = torch.zeros(1, int(m.context_length), dtype=torch.long)
    tok[0, :7] = torch.tensor([49406, 320, 1125, 539, 320, 2368, 49407])
    mean = torch.tensor(MEAN).view(1, 3, 1, 1)
    std = torch.tensor(STD).view(1, 3, 1, 1)
    if a.crop_mode == "center":
        side = min(fw, fh)
        x0, y0 = int((fw - side) / 2 + 0.5), int((fh - side) / 2 + 0.5)
        cw = ch = side
    else:
        x0, y0, cw, ch = 0, 0, fw, fh

    def preprocess():
        x = frame[y0:y0 + ch, x0:x0 + cw].permute(2, 0, 1)[None].float()
        x = F.interpolate(x, size=(r, r), mode="bicubic", antialias=True, align_corners=False)
        return (x / 255.0 - mean) / std

    out = {"torch": torch.__version__, "threads": torch.get_num_threads(), "blas": blas,
           "resolution": r}
    with torch.inference_mode():
        out["image"] = timed(lambda: m.encode_image_dense(img), a.images, a.warmup)
        out["frame"] = timed(lambda: m.encode_image_dense(preprocess()), a.images, a.warmup)
        out["preprocess"] = timed(preprocess, a.images, a.warmup)
        out["text"] = timed(lambda: m.encode_text(tok), a.texts, a.warmup)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
