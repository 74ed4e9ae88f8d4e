"""CLIP ViT (openai/CLIP's architecture and parameter names) with SAGE's dense head.

A re-implementation of openai/CLIP's ViT model: every state_dict key and shape equals
openai's (visual.conv1.weight, visual.transformer.resblocks.N.attn.in_proj_weight, ...,
token_embedding.weight, text_projection, logit_scale), so a released checkpoint loads with
load_state_dict(strict=True). Conventions as openai's: pre-LN blocks, LayerNorm computed in
float32, QuickGELU (or nn.GELU for open_clip models trained with it), causal text mask,
text pooled at the EOT token = argmax of the ids (EOT 49407 is the largest id).

TorchScript interface (what sage::clip::LibTorchEncoder calls):
  encode_image_dense(images [B,3,R,R] float32, already CLIP-normalised) -> [B, 1+G*G, D]
      row 0: the global embedding (class-token path, = openai's encode_image);
      rows 1..G*G: MaskCLIP dense patch features, patch (r, c) at row 1 + r*G + c.
      Dense head ("value_residual_mlp"): in the LAST block, for every token x
        v = x + out_proj(v_proj(ln_1(x)));  v = v + mlp(ln_2(v));  ln_post(v) @ proj
      (the attention of the last block is replaced by the value path; the class token's
      own dense row is dropped).
  encode_text(tokens [B,C] int64) -> [B, D]
  Outputs are NOT L2-normalised (the C++ encoder normalises).
Attributes: sage_clip_format (1), model_id, feature_type ("maskclip_dense"), dense_head,
activation, input_resolution, patch_size, grid_size, embed_dim, context_length, vocab_size.

The last block is evaluated once for both outputs: q/k/v come from one in_proj, the class
token attends (its query only), and out_proj + MLP run on [class output; every value].
"""

import math
from collections import OrderedDict
from dataclasses import asdict, dataclass, replace
from typing import Dict, List, Optional, Tuple

import torch
import torch.nn.functional as F
from torch import nn

SAGE_CLIP_FORMAT = 1
FEATURE_TYPE = "maskclip_dense"
DENSE_HEAD = "value_residual_mlp"
SOT_TOKEN = 49406
EOT_TOKEN = 49407


@dataclass(frozen=True)
class ClipConfig:
    embed_dim: int
    image_resolution: int
    vision_layers: int
    vision_width: int
    vision_heads: int
    vision_patch_size: int
    context_length: int
    vocab_size: int
    text_width: int
    text_heads: int
    text_layers: int
    activation: str = "quick_gelu"  # "quick_gelu" (openai) | "gelu" (most open_clip models)

    @property
    def grid_size(self) -> int:
        return self.image_resolution // self.vision_patch_size

    def check(self) -> None:
        if self.image_resolution % self.vision_patch_size != 0:
            raise ValueError("image_resolution must be a multiple of vision_patch_size")
        if self.vision_width % self.vision_heads or self.text_width % self.text_heads:
            raise ValueError("widths must be multiples of the head counts")
        if self.activation not in ("quick_gelu", "gelu"):
            raise ValueError(f"activation must be quick_gelu or gelu, got {self.activation!r}")


PRESETS: Dict[str, ClipConfig] = {
    # openai ViT-B/32: heads = width // 64, as openai's build_model().
    "vit-b-32": ClipConfig(embed_dim=512, image_resolution=224, vision_layers=12,
                           vision_width=768, vision_heads=12, vision_patch_size=32,
                           context_length=77, vocab_size=49408, text_width=512, text_heads=8,
                           text_layers=12),
    # Unit tests: the same 224 px input and 7x7 grid, the real vocabulary size (so real
    # tokenizer ids work), narrow and shallow.
    "tiny": ClipConfig(embed_dim=32, image_resolution=224, vision_layers=2, vision_width=64,
                       vision_heads=2, vision_patch_size=32, context_length=77,
                       vocab_size=49408, text_width=64, text_heads=2, text_layers=2),
}


def preset(name: str, activation: Optional[str] = None) -> ClipConfig:
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(sorted(PRESETS))}")
    cfg = PRESETS[name]
    return replace(cfg, activation=activation) if activation else cfg


class LayerNorm(nn.LayerNorm):
    """LayerNorm computed in float32 (openai's fp16 guard)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        orig = x.dtype
        return F.layer_norm(x.to(torch.float32), self.normalized_shape, self.weight.float(),
                            self.bias.float(), self.eps).to(orig)


class QuickGELU(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * torch.sigmoid(1.702 * x)


class ResidualAttentionBlock(nn.Module):
    def __init__(self, d_model: int, n_head: int, activation: str):
        super().__init__()
        self.attn = nn.MultiheadAttention(d_model, n_head)
        self.ln_1 = LayerNorm(d_model)
        act = QuickGELU() if activation == "quick_gelu" else nn.GELU()
        self.mlp = nn.Sequential(OrderedDict([
            ("c_fc", nn.Linear(d_model, d_model * 4)),
            ("gelu", act),
            ("c_proj", nn.Linear(d_model * 4, d_model)),
        ]))
        self.ln_2 = LayerNorm(d_model)
        self.n_head = n_head
        self.d_model = d_model

    def forward(self, x: torch.Tensor, attn_mask: Optional[torch.Tensor]) -> torch.Tensor:
        # x: [L, N, W] (sequence first, as openai)
        y = self.ln_1(x)
        x = x + self.attn(y, y, y, need_weights=False, attn_mask=attn_mask)[0]
        x = x + self.mlp(self.ln_2(x))
        return x

    def forward_dense(self, x: torch.Tensor) -> torch.Tensor:
        """[L, N, W] -> [1 + L, N, W]: row 0 the normal block output of token 0 (class),
        rows 1.. the value path (MaskCLIP) of every token, each with residual and MLP."""
        L, N, W = x.shape[0], x.shape[1], x.shape[2]
        h = self.n_head
        hd = W // h
        y = self.ln_1(x)
        qkv = F.linear(y, self.attn.in_proj_weight, self.attn.in_proj_bias)  # [L, N, 3W]
        q0 = qkv[0:1, :, 0:W]
        k = qkv[:, :, W:2 * W]
        v = qkv[:, :, 2 * W:3 * W]
        # heads as nn.MultiheadAttention: [N*h, len, hd]
        qh = q0.reshape(1, N * h, hd).transpose(0, 1) * (1.0 / math.sqrt(hd))
        kh = k.reshape(L, N * h, hd).transpose(0, 1)
        vh = v.reshape(L, N * h, hd).transpose(0, 1)
        a = torch.softmax(torch.bmm(qh, kh.transpose(1, 2)), dim=-1)  # [N*h, 1, L]
        o0 = torch.bmm(a, vh).transpose(0, 1).reshape(1, N, W)
        z = F.linear(torch.cat([o0, v], dim=0), self.attn.out_proj.weight,
                     self.attn.out_proj.bias)
        xs = torch.cat([x[0:1], x], dim=0) + z
        return xs + self.mlp(self.ln_2(xs))


class Transformer(nn.Module):
    def __init__(self, width: int, layers: int, heads: int, activation: str):
        super().__init__()
        self.width = width
        self.layers = layers
        # ModuleList (openai: Sequential): same state_dict names, and the mask is an argument.
        self.resblocks = nn.ModuleList(
            [ResidualAttentionBlock(width, heads, activation) for _ in range(layers)])

    def forward(self, x: torch.Tensor, attn_mask: Optional[torch.Tensor]) -> torch.Tensor:
        for blk in self.resblocks:
            x = blk(x, attn_mask)
        return x

    def forward_dense(self, x: torch.Tensor) -> torch.Tensor:
        """All blocks but the last as usual, the last through forward_dense()."""
        i = 0
        for blk in self.resblocks:
            if i + 1 < self.layers:
                x = blk(x, None)
            else:
                x = blk.forward_dense(x)
            i += 1
        return x


class VisionTransformer(nn.Module):
    def __init__(self, cfg: ClipConfig):
        super().__init__()
        width = cfg.vision_width
        self.input_resolution = cfg.image_resolution
        self.output_dim = cfg.embed_dim
        self.conv1 = nn.Conv2d(3, width, kernel_size=cfg.vision_patch_size,
                               stride=cfg.vision_patch_size, bias=False)
        scale = width ** -0.5
        self.class_embedding = nn.Parameter(scale * torch.randn(width))
        self.positional_embedding = nn.Parameter(scale * torch.randn(cfg.grid_size ** 2 + 1,
                                                                     width))
        self.ln_pre = LayerNorm(width)
        self.transformer = Transformer(width, cfg.vision_layers, cfg.vision_heads,
                                       cfg.activation)
        self.ln_post = LayerNorm(width)
        self.proj = nn.Parameter(scale * torch.randn(width, cfg.embed_dim))

    def tokens(self, x: torch.Tensor) -> torch.Tensor:
        """[N,3,R,R] -> ln_pre'd tokens [1+G*G, N, W] (sequence first)."""
        x = self.conv1(x)  # [N, W, G, G]
        x = x.reshape(x.shape[0], x.shape[1], -1).permute(0, 2, 1)  # [N, G*G, W] row-major
        cls = self.class_embedding.to(x.dtype) + torch.zeros(x.shape[0], 1, x.shape[-1],
                                                             dtype=x.dtype, device=x.device)
        x = torch.cat([cls, x], dim=1) + self.positional_embedding.to(x.dtype)
        return self.ln_pre(x).permute(1, 0, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """openai's VisionTransformer.forward: the global embedding [N, D]."""
        x = self.transformer(self.tokens(x), None).permute(1, 0, 2)
        return self.ln_post(x[:, 0, :]) @ self.proj

    def forward_dense(self, x: torch.Tensor) -> torch.Tensor:
        """[N, 1+G*G, D]: global row, then the dense patch rows (row-major)."""
        y = self.transformer.forward_dense(self.tokens(x)).permute(1, 0, 2)  # [N, 2+G*G, W]
        y = torch.cat([y[:, 0:1], y[:, 2:]], dim=1)  # drop the class token's value row
        return self.ln_post(y) @ self.proj


class ClipModel(nn.Module):
    """openai's CLIP (ViT) with the state_dict layout of openai/CLIP model.py."""

    def __init__(self, cfg: ClipConfig, model_id: str = "unnamed"):
        super().__init__()
        cfg.check()
        self.visual = VisionTransformer(cfg)
        self.transformer = Transformer(cfg.text_width, cfg.text_layers, cfg.text_heads,
                                       cfg.activation)
        self.token_embedding = nn.Embedding(cfg.vocab_size, cfg.text_width)
        self.positional_embedding = nn.Parameter(torch.empty(cfg.context_length,
                                                             cfg.text_width))
        self.ln_final = LayerNorm(cfg.text_width)
        self.text_projection = nn.Parameter(torch.empty(cfg.text_width, cfg.embed_dim))
        self.logit_scale = nn.Parameter(torch.ones([]) * math.log(1 / 0.07))
        # Read by the C++ encoder (module attributes survive torch.jit.script / save).
        self.sage_clip_format: int = SAGE_CLIP_FORMAT
        self.model_id: str = model_id
        self.feature_type: str = FEATURE_TYPE
        self.dense_head: str = DENSE_HEAD
        self.activation: str = cfg.activation
        self.input_resolution: int = cfg.image_resolution
        self.patch_size: int = cfg.vision_patch_size
        self.grid_size: int = cfg.grid_size
        self.embed_dim: int = cfg.embed_dim
        self.context_length: int = cfg.context_length
        self.vocab_size: int = cfg.vocab_size
        self.initialize_parameters(cfg)

    def initialize_parameters(self, cfg: ClipConfig) -> None:
        """openai's init (model.py initialize_parameters), applied to both towers."""
        nn.init.normal_(self.token_embedding.weight, std=0.02)
        nn.init.normal_(self.positional_embedding, std=0.01)
        for tr in (self.transformer, self.visual.transformer):
            proj_std = (tr.width ** -0.5) * ((2 * tr.layers) ** -0.5)
            attn_std = tr.width ** -0.5
            fc_std = (2 * tr.width) ** -0.5
            for block in tr.resblocks:
                nn.init.normal_(block.attn.in_proj_weight, std=attn_std)
                nn.init.normal_(block.attn.out_proj.weight, std=proj_std)
                nn.init.normal_(block.mlp.c_fc.weight, std=fc_std)
                nn.init.normal_(block.mlp.c_proj.weight, std=proj_std)
        nn.init.normal_(self.text_projection, std=cfg.text_width ** -0.5)

    def _check_images(self, images: torch.Tensor) -> None:
        r = self.input_resolution
        if images.dim() != 4 or images.size(1) != 3 or images.size(2) != r or \
                images.size(3) != r:
            raise ValueError("encode_image_dense: expected images [B, 3, " + str(r) + ", " +
                             str(r) + "]")

    @torch.jit.export
    def encode_image(self, images: torch.Tensor) -> torch.Tensor:
        """openai's encode_image: [B, D] global embeddings (not normalised)."""
        self._check_images(images)
        return self.visual(images.to(self.visual.conv1.weight.dtype))

    @torch.jit.export
    def encode_image_dense(self, images: torch.Tensor) -> torch.Tensor:
        self._check_images(images)
        return self.visual.forward_dense(images.to(self.visual.conv1.weight.dtype))

    @torch.jit.export
    def encode_text(self, tokens: torch.Tensor) -> torch.Tensor:
        if tokens.dim() != 2 or tokens.size(1) != self.context_length:
            raise ValueError("encode_text: expected tokens [B, " + str(self.context_length) +
                             "] int64")
        dtype = self.visual.conv1.weight.dtype
        x = self.token_embedding(tokens).to(dtype) + self.positional_embedding.to(dtype)
        n = self.context_length
        mask = torch.full((n, n), float("-inf"), dtype=dtype, device=x.device).triu(1)
        x = self.transformer(x.permute(1, 0, 2), mask).permute(1, 0, 2)
        x = self.ln_final(x)
        eot = tokens.argmax(dim=-1)
        return x[torch.arange(x.shape[0], device=x.device), eot] @ self.text_projection

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.encode_image_dense(images)


def expected_shapes(cfg: ClipConfig) -> "OrderedDict[str, Tuple[int, ...]]":
    """state_dict name -> shape of the openai layout for `cfg` (built on the meta device
    would be cheaper, but 1.13's MultiheadAttention init needs real tensors)."""
    with torch.random.fork_rng():
        m = ClipModel(cfg)
    return OrderedDict((k, tuple(v.shape)) for k, v in m.state_dict().items())


def script(model: ClipModel) -> torch.jit.ScriptModule:
    model.eval()
    return torch.jit.script(model)


def config_dict(cfg: ClipConfig) -> dict:
    return asdict(cfg)


def param_lines(names_shapes: List[Tuple[str, Tuple[int, ...]]]) -> List[str]:
    """The committed list format: `name dim0xdim1x...` ("scalar" for 0-d), sorted by name."""
    out = []
    for name, shape in sorted(names_shapes):
        out.append(f"{name} {'x'.join(str(s) for s in shape) if shape else 'scalar'}")
    return out
