#!/usr/bin/python3
"""Convert a CLIP ViT checkpoint into SAGE's TorchScript module (sage_clip_model.py).

usage: /usr/bin/python3 tools/clip/convert_openai.py SRC.pt OUT.pt [--preset vit-b-32]
           [--model-id ViT-B/32@openai] [--activation quick_gelu|gelu]

Supported SRC formats (all CPU-loaded, fp16 weights are cast to fp32):
  - openai/CLIP's released TorchScript archive (e.g. ViT-B-32.pt): torch.jit.load(SRC)
    .state_dict(); its extra entries input_resolution / context_length / vocab_size are
    checked against the preset and dropped, as openai's build_model() does.
  - a torch.save'd state_dict in the openai layout (what openai's build_model() takes).
  - an open_clip checkpoint whose keys map 1:1 onto the openai layout: a state_dict, or a
    training checkpoint {"state_dict": {...}} whose keys may carry DistributedDataParallel's
    "module." prefix. open_clip's LAION-trained models use nn.GELU: pass --activation gelu
    (the activation cannot be read from the keys; openai's models use QuickGELU).
Every key and shape is checked against the preset; the error lists missing, unexpected and
mismatched keys. The output is checked with one image and one text before it is written.
"""

import argparse
import os
import sys
import zipfile
from typing import Dict, List, Optional

import torch

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sage_clip_model as scm  # noqa: E402

# Entries of openai's TorchScript archives that are not parameters.
OPENAI_EXTRA_KEYS = ("input_resolution", "context_length", "vocab_size")


class ConversionError(Exception):
    pass


def load_checkpoint(path: str) -> Dict[str, torch.Tensor]:
    """The state_dict of SRC (TorchScript archive or torch.save'd dict), on the CPU."""
    if not os.path.exists(path):
        raise ConversionError(f"{path}: no such file")
    if not os.path.isfile(path):
        raise ConversionError(f"{path}: not a regular file")
    if not zipfile.is_zipfile(path):
        # Both TorchScript archives and torch.save (since 1.6) write zip files; the legacy
        # pickle format of torch.save is still accepted below.
        with open(path, "rb") as f:
            head = f.read(2)
        if head != b"\x80\x02":
            raise ConversionError(f"{path}: neither a TorchScript archive nor a torch.save "
                                  "file (not a zip archive nor a legacy pickle)")
    jit_error = None
    try:
        return dict(torch.jit.load(path, map_location="cpu").state_dict())
    except Exception as e:  # noqa: BLE001 - any failure means "not a TorchScript archive"
        jit_error = e
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001
        raise ConversionError(f"{path}: cannot be read as a TorchScript archive "
                              f"({str(jit_error).splitlines()[0]}) nor as a torch.save'd "
                              f"state_dict ({str(e).splitlines()[0]})") from e
    if isinstance(obj, dict) and "state_dict" in obj and isinstance(obj["state_dict"], dict):
        obj = obj["state_dict"]
    if not isinstance(obj, dict):
        raise ConversionError(f"{path}: torch.load gave a {type(obj).__name__}, not a "
                              "state_dict")
    sd = {}
    for k, v in obj.items():
        if not isinstance(k, str) or not isinstance(v, torch.Tensor):
            raise ConversionError(f"{path}: entry {k!r} is not a named tensor; not a "
                                  "state_dict")
        sd[k] = v
    if sd and all(k.startswith("module.") for k in sd):
        sd = {k[len("module."):]: v for k, v in sd.items()}
    return sd


def check_keys(sd: Dict[str, torch.Tensor], cfg: scm.ClipConfig,
               expected: Dict[str, tuple]) -> Dict[str, torch.Tensor]:
    """Drops openai's extra entries (checking their values) and verifies every key and shape;
    returns the fp32 state_dict."""
    sd = dict(sd)
    problems: List[str] = []
    want_extra = {"input_resolution": cfg.image_resolution,
                  "context_length": cfg.context_length, "vocab_size": cfg.vocab_size}
    for k in OPENAI_EXTRA_KEYS:
        if k in sd:
            v = sd.pop(k)
            if v.numel() != 1 or int(v.item()) != want_extra[k]:
                problems.append(f"{k} = {v.tolist()} but the preset has {want_extra[k]}")
    missing = [k for k in expected if k not in sd]
    unexpected = [k for k in sd if k not in expected]
    mismatched = [f"{k}: checkpoint {list(sd[k].shape)}, preset {list(expected[k])}"
                  for k in expected if k in sd and tuple(sd[k].shape) != expected[k]]
    not_float = [f"{k}: {sd[k].dtype}" for k in expected
                 if k in sd and not sd[k].is_floating_point()]
    if missing:
        problems.append(f"{len(missing)} missing keys: " + ", ".join(missing[:20]) +
                        (" ..." if len(missing) > 20 else ""))
    if unexpected:
        problems.append(f"{len(unexpected)} unexpected keys: " + ", ".join(unexpected[:20]) +
                        (" ..." if len(unexpected) > 20 else ""))
    if mismatched:
        problems.append(f"{len(mismatched)} shape mismatches: " + "; ".join(mismatched[:20]))
    if not_float:
        problems.append("non-floating-point parameters: " + ", ".join(not_float[:20]))
    if problems:
        raise ConversionError("checkpoint does not match the preset:\n  " +
                              "\n  ".join(problems))
    out = {}
    for k, v in sd.items():
        v = v.detach().to(torch.float32)
        if not torch.isfinite(v).all():
            raise ConversionError(f"{k} has non-finite values")
        out[k] = v
    return out


def convert_state_dict(sd: Dict[str, torch.Tensor], cfg: scm.ClipConfig,
                       model_id: str) -> torch.jit.ScriptModule:
    """openai-layout state_dict -> checked, scripted SAGE module (eval mode, fp32, CPU)."""
    with torch.random.fork_rng():
        model = scm.ClipModel(cfg, model_id)
    expected = {k: tuple(v.shape) for k, v in model.state_dict().items()}
    sd = check_keys(sd, cfg, expected)
    model.load_state_dict(sd, strict=True)
    module = scm.script(model)
    self_check(module, cfg)
    return module


def self_check(module: torch.jit.ScriptModule, cfg: scm.ClipConfig) -> None:
    """One image and one text through the scripted module: shapes and finiteness."""
    r = cfg.image_resolution
    with torch.inference_mode():
        img = torch.linspace(-1.5, 1.5, 3 * r * r).reshape(1, 3, r, r)
        d = module.encode_image_dense(img)
        g = module.encode_image(img)
        tok = torch.zeros(1, cfg.context_length, dtype=torch.long)
        tok[0, 0] = min(scm.SOT_TOKEN, cfg.vocab_size - 2)
        tok[0, 1] = min(scm.EOT_TOKEN, cfg.vocab_size - 1)
        t = module.encode_text(tok)
    if tuple(d.shape) != (1, 1 + cfg.grid_size ** 2, cfg.embed_dim):
        raise ConversionError(f"self-check: encode_image_dense gave {list(d.shape)}")
    if tuple(t.shape) != (1, cfg.embed_dim):
        raise ConversionError(f"self-check: encode_text gave {list(t.shape)}")
    if not (torch.isfinite(d).all() and torch.isfinite(t).all()):
        raise ConversionError("self-check: non-finite outputs")
    if not torch.allclose(d[:, 0], g, atol=1e-4, rtol=1e-4):
        raise ConversionError("self-check: dense row 0 differs from encode_image")


def save(module: torch.jit.ScriptModule, out: str) -> None:
    """Writes atomically (OUT.tmp, then rename)."""
    d = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(d):
        raise ConversionError(f"{out}: directory {d} does not exist")
    tmp = out + ".tmp"
    torch.jit.save(module, tmp)
    os.replace(tmp, out)


def convert_file(src: str, out: str, preset: str = "vit-b-32",
                 model_id: Optional[str] = None, activation: Optional[str] = None) -> str:
    cfg = scm.preset(preset, activation)
    sd = load_checkpoint(src)
    if model_id is None:
        model_id = "ViT-B/32@openai" if preset == "vit-b-32" else f"{preset}@" + \
            os.path.basename(src)
    module = convert_state_dict(sd, cfg, model_id)
    save(module, out)
    return model_id


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(
        description="Convert an openai/CLIP (or 1:1 open_clip) ViT checkpoint into SAGE's "
                    "TorchScript CLIP module with the MaskCLIP dense head.")
    p.add_argument("src", help="openai TorchScript archive (ViT-B-32.pt) or torch.save'd "
                               "state_dict")
    p.add_argument("out", help="output TorchScript module for LibTorchEncoder")
    p.add_argument("--preset", default="vit-b-32", choices=sorted(scm.PRESETS))
    p.add_argument("--model-id", default=None,
                   help="stored in the module and every embedding message (default "
                        "'ViT-B/32@openai' for vit-b-32)")
    p.add_argument("--activation", choices=["quick_gelu", "gelu"], default=None,
                   help="MLP activation (default quick_gelu as openai; gelu for "
                        "LAION-trained open_clip models)")
    a = p.parse_args(argv)
    try:
        mid = convert_file(a.src, a.out, a.preset, a.model_id, a.activation)
    except (ConversionError, ValueError) as e:
        print(f"convert_openai: {e}", file=sys.stderr)
        return 1
    print(f"wrote {a.out} (model_id {mid!r}, preset {a.preset})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
