#!/usr/bin/python3
"""Seeded random-weight CLIP models and reference outputs for SAGE's tests and benchmark.

usage: /usr/bin/python3 tools/clip/make_test_model.py --preset tiny|vit-b-32 --seed N
           --out DIR [--checkpoints both|state_dict|jit|none] [--force]

Writes DIR/<preset>-seed<N>/ (nothing is committed; vit-b-32 is ~600 MB per file):
  openai_state_dict.pt  torch.save'd state_dict in openai/CLIP's layout (fp32 tensors)
  openai_jit.pt         a TorchScript archive like openai's released ViT-B-32.pt: fp16
                        weights, extra entries input_resolution / context_length /
                        vocab_size, methods encode_image / encode_text
  model.pt              the SAGE module, made by convert_openai.convert_state_dict()
  ref/*.f32|*.i64|*.u8  raw little-endian reference arrays; index.json describes them
  stamp.json            written last: preset, seed, checkpoints and the sha256 of the tools'
                        sources; a run with an equal stamp does nothing ("up to date")
Weights: openai's initialisation (model.py initialize_parameters), plus random LayerNorm
gains/biases and attention biases so that every parameter matters, all rounded to
fp16-representable values so that the fp16 archive and the fp32 state_dict convert to
bit-identical modules. Concurrent runs serialise on DIR/<name>.lock (fcntl).
Reference outputs are the module's raw (un-normalised) outputs, one input at a time.
Token ids are real CLIP tokenizer ids (every preset has vocab 49408).
"""

import argparse
import fcntl
import hashlib
import json
import os
import shutil
import sys
import time
from typing import Dict, List, Optional

import numpy as np
import torch
from torch import nn

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import convert_openai  # noqa: E402
import preprocess_ref  # noqa: E402
import sage_clip_model as scm  # noqa: E402

FORMAT = 1
SOURCES = ("sage_clip_model.py", "convert_openai.py", "preprocess_ref.py",
           "make_test_model.py")


def _pad(ids: List[int], n: int = 77) -> List[int]:
    return ids + [0] * (n - len(ids))


# Real tokenizer ids: "a photo of a cat" = [49406, 320, 1125, 539, 320, 2368, 49407].
TEXTS: Dict[str, List[int]] = {
    "a_photo_of_a_cat": _pad([49406, 320, 1125, 539, 320, 2368, 49407]),
    # same up to EOT, different afterwards: must give the same embedding (EOT pooling +
    # causal mask)
    "a_photo_of_a_cat_junk_after_eot": _pad([49406, 320, 1125, 539, 320, 2368, 49407, 1929,
                                             530, 1000, 4, 49406]),
    # EOT moved one token earlier: a different embedding
    "a_photo_of_a": _pad([49406, 320, 1125, 539, 320, 49407]),
    "empty": _pad([49406, 49407]),
    "full_length": [49406] + [(i * 7919) % 49000 + 256 for i in range(75)] + [49407],
}


def source_hash() -> str:
    h = hashlib.sha256()
    for name in SOURCES:
        with open(os.path.join(HERE, name), "rb") as f:
            h.update(name.encode() + b"\0" + f.read())
    return h.hexdigest()


def make_model(cfg: scm.ClipConfig, seed: int) -> scm.ClipModel:
    torch.manual_seed(seed)
    model = scm.ClipModel(cfg, "unnamed")
    with torch.no_grad():
        for name, p in model.named_parameters():
            if name.endswith(("ln_1.weight", "ln_2.weight", "ln_pre.weight", "ln_post.weight",
                              "ln_final.weight")):
                p.copy_(1.0 + 0.1 * torch.randn_like(p))
            elif name.endswith(("ln_1.bias", "ln_2.bias", "ln_pre.bias", "ln_post.bias",
                                "ln_final.bias", "in_proj_bias", "out_proj.bias")):
                p.copy_(0.05 * torch.randn_like(p))
            elif name == "logit_scale":
                p.fill_(4.6052)
        for p in model.parameters():
            p.copy_(p.half().float())
    return model.eval()


class OpenAIStyleArchive(nn.Module):
    """The layout of openai's released TorchScript CLIP: state_dict = parameters + the int
    entries input_resolution, context_length, vocab_size; methods encode_image/encode_text."""

    def __init__(self, m: scm.ClipModel):
        super().__init__()
        self.visual = m.visual
        self.transformer = m.transformer
        self.token_embedding = m.token_embedding
        self.positional_embedding = m.positional_embedding
        self.ln_final = m.ln_final
        self.text_projection = m.text_projection
        self.logit_scale = m.logit_scale
        self.register_buffer("input_resolution", torch.tensor(m.input_resolution))
        self.register_buffer("context_length", torch.tensor(m.context_length))
        self.register_buffer("vocab_size", torch.tensor(m.vocab_size))

    @torch.jit.export
    def encode_image(self, image: torch.Tensor) -> torch.Tensor:
        return self.visual(image.to(self.visual.conv1.weight.dtype))

    @torch.jit.export
    def encode_text(self, text: torch.Tensor) -> torch.Tensor:
        dtype = self.visual.conv1.weight.dtype
        x = self.token_embedding(text).to(dtype) + self.positional_embedding.to(dtype)
        n = x.shape[1]
        mask = torch.full((n, n), float("-inf"), dtype=dtype, device=x.device).triu(1)
        x = self.transformer(x.permute(1, 0, 2), mask).permute(1, 0, 2)
        x = self.ln_final(x)
        return x[torch.arange(x.shape[0]), text.argmax(dim=-1)] @ self.text_projection

    def forward(self, image: torch.Tensor, text: torch.Tensor):
        return self.encode_image(image), self.encode_text(text)


def synthetic_frame(width: int, height: int, seed: int) -> np.ndarray:
    """A seeded 'scene': colour gradients, a few rectangles, pixel noise. [H, W, 3] uint8."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:height, 0:width].astype(np.float64)
    img = np.stack([255.0 * x / max(width - 1, 1), 255.0 * y / max(height - 1, 1),
                    127.5 + 100.0 * np.sin(x / 37.0) * np.cos(y / 23.0)], axis=-1)
    for _ in range(8):
        x0, y0 = rng.integers(0, width), rng.integers(0, height)
        w, h = rng.integers(width // 16, width // 3), rng.integers(height // 16, height // 3)
        img[y0:y0 + h, x0:x0 + w] = rng.integers(0, 256, size=3)
    img += rng.normal(0.0, 12.0, size=img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


class RefWriter:
    def __init__(self, d: str):
        self.dir = d
        os.makedirs(os.path.join(d, "ref"), exist_ok=True)

    def write(self, name: str, a: np.ndarray, dtype: str) -> str:
        rel = os.path.join("ref", name)
        np.ascontiguousarray(a).astype(dtype).tofile(os.path.join(self.dir, rel))
        return rel


def generate(cfg: scm.ClipConfig, preset: str, seed: int, d: str, checkpoints: str,
             n_images: int, frames: List[str]) -> dict:
    t0 = time.time()
    model = make_model(cfg, seed)
    model_id = f"sage-test-{preset}-seed{seed}"
    sd = {k: v.clone() for k, v in model.state_dict().items()}
    index: dict = {"format": FORMAT, "preset": preset, "seed": seed, "model_id": model_id,
                   "config": scm.config_dict(cfg), "grid_size": cfg.grid_size,
                   "embed_dim": cfg.embed_dim, "model": "model.pt", "checkpoints": {}}
    if checkpoints in ("both", "state_dict"):
        torch.save(sd, os.path.join(d, "openai_state_dict.pt"))
        index["checkpoints"]["state_dict"] = "openai_state_dict.pt"
    if checkpoints in ("both", "jit"):
        arch = torch.jit.script(OpenAIStyleArchive(make_model(cfg, seed)).eval())
        arch.half()
        torch.jit.save(arch, os.path.join(d, "openai_jit.pt"))
        index["checkpoints"]["jit"] = "openai_jit.pt"
    module = convert_openai.convert_state_dict(sd, cfg, model_id)
    convert_openai.save(module, os.path.join(d, "model.pt"))
    del model
    w = RefWriter(d)
    r = cfg.image_resolution
    gen = torch.Generator().manual_seed(seed + 1000)
    index["images"] = []
    with torch.inference_mode():
        for i in range(n_images):
            img = torch.randn(3, r, r, generator=gen)
            out = module.encode_image_dense(img[None])[0]
            index["images"].append({
                "name": f"noise{i}", "input": w.write(f"image{i}.f32", img.numpy(), "<f4"),
                "output": w.write(f"image{i}_out.f32", out.numpy(), "<f4"),
                "output_shape": list(out.shape)})
        index["frames"] = []
        if frames:
            fw, fh = 640, 480
            frame = synthetic_frame(fw, fh, seed)
            rel = w.write("frame.u8", frame, "u1")
            for mode in frames:
                crop = preprocess_ref.grid_crop(fw, fh, mode)
                inp = preprocess_ref.preprocess(frame, crop, r)
                out = module.encode_image_dense(torch.from_numpy(inp)[None])[0]
                index["frames"].append({
                    "name": f"frame_{mode}", "rgb8": rel, "width": fw, "height": fh,
                    "crop_mode": mode, "crop": list(crop),
                    "input": w.write(f"frame_{mode}.f32", inp, "<f4"),
                    "output": w.write(f"frame_{mode}_out.f32", out.numpy(), "<f4"),
                    "output_shape": list(out.shape)})
        index["texts"] = []
        for name, ids in TEXTS.items():
            tok = torch.tensor([ids], dtype=torch.long)
            out = module.encode_text(tok)[0]
            index["texts"].append({
                "name": name, "tokens": w.write(f"text_{name}.i64", tok[0].numpy(), "<i8"),
                "output": w.write(f"text_{name}_out.f32", out.numpy(), "<f4")})
    index["generation_s"] = round(time.time() - t0, 2)
    return index


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--preset", required=True, choices=sorted(scm.PRESETS))
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--out", required=True, help="parent directory")
    p.add_argument("--checkpoints", choices=["both", "state_dict", "jit", "none"],
                   default="both")
    p.add_argument("--images", type=int, default=None,
                   help="random preprocessed inputs (default 3 tiny, 1 vit-b-32)")
    p.add_argument("--force", action="store_true", help="regenerate even when up to date")
    a = p.parse_args(argv)
    cfg = scm.preset(a.preset)
    n_images = a.images if a.images is not None else (3 if a.preset == "tiny" else 1)
    frames = ["center", "squash"]
    name = f"{a.preset}-seed{a.seed}"
    os.makedirs(a.out, exist_ok=True)
    final = os.path.join(a.out, name)
    stamp = {"format": FORMAT, "preset": a.preset, "seed": a.seed,
             "checkpoints": a.checkpoints, "images": n_images, "sources": source_hash(),
             "torch": torch.__version__}
    with open(os.path.join(a.out, name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        stamp_path = os.path.join(final, "stamp.json")
        if not a.force and os.path.isfile(stamp_path):
            try:
                with open(stamp_path) as f:
                    if json.load(f) == stamp:
                        print(f"{final}: up to date")
                        return 0
            except (OSError, ValueError):
                pass
        tmp = os.path.join(a.out, f".{name}.tmp{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        os.makedirs(tmp)
        try:
            torch.set_num_threads(max(1, min(2, os.cpu_count() or 1)))
            index = generate(cfg, a.preset, a.seed, tmp, a.checkpoints, n_images, frames)
            with open(os.path.join(tmp, "index.json"), "w") as f:
                json.dump(index, f, indent=1)
            with open(os.path.join(tmp, "stamp.json"), "w") as f:
                json.dump(stamp, f, indent=1)
            shutil.rmtree(final, ignore_errors=True)
            os.replace(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    print(f"{final}: generated in {index['generation_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
