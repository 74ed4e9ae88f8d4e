#!/usr/bin/python3
"""Unit tests of tools/clip (needs /usr/bin/python3 with python3-torch and numpy).

The oracle below recomputes CLIP from the raw state_dict in float64 with explicit per-head
attention, hand-written LayerNorm and QuickGELU, and the MaskCLIP dense head token by token:
it shares no code with sage_clip_model.py.
Run: /usr/bin/python3 tools/clip/sage_clip_test.py [-v]  (exit 77 = skipped: no torch)
"""

import math
import os
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True
try:
    import numpy as np
    import torch
    import torch.nn.functional as F
except ImportError as e:  # CTest: SKIP_RETURN_CODE 77
    print(f"SKIP: {sys.executable} cannot import torch / numpy ({e}); install python3-torch")
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import convert_openai as co  # noqa: E402
import make_test_model as mtm  # noqa: E402
import preprocess_ref as pr  # noqa: E402
import sage_clip_model as scm  # noqa: E402

REPO = os.path.dirname(os.path.dirname(HERE))


# ---------------------------------------------------------------- float64 oracle
def _ln(x, w, b, eps=1e-5):
    mu = x.mean(-1, keepdim=True)
    var = ((x - mu) ** 2).mean(-1, keepdim=True)
    return (x - mu) / torch.sqrt(var + eps) * w + b


def _mlp(sd, p, x):
    h = x @ sd[p + "mlp.c_fc.weight"].T + sd[p + "mlp.c_fc.bias"]
    h = h * (1.0 / (1.0 + torch.exp(-1.702 * h)))
    return h @ sd[p + "mlp.c_proj.weight"].T + sd[p + "mlp.c_proj.bias"]


def _attn(sd, p, x, heads, causal):
    """x [L, W] -> [L, W], one sequence, heads one at a time."""
    L, W = x.shape
    wq, wk, wv = sd[p + "attn.in_proj_weight"].chunk(3)
    bq, bk, bv = sd[p + "attn.in_proj_bias"].chunk(3)
    q, k, v = x @ wq.T + bq, x @ wk.T + bk, x @ wv.T + bv
    hd = W // heads
    out = torch.zeros_like(x)
    for h in range(heads):
        s = slice(h * hd, (h + 1) * hd)
        a = q[:, s] @ k[:, s].T / math.sqrt(hd)
        if causal:
            a = a + torch.triu(torch.full((L, L), float("-inf"), dtype=x.dtype), 1)
        out[:, s] = torch.softmax(a, -1) @ v[:, s]
    return out @ sd[p + "attn.out_proj.weight"].T + sd[p + "attn.out_proj.bias"]


def _block(sd, p, x, heads, causal=False):
    x = x + _attn(sd, p, _ln(x, sd[p + "ln_1.weight"], sd[p + "ln_1.bias"]), heads, causal)
    return x + _mlp(sd, p, _ln(x, sd[p + "ln_2.weight"], sd[p + "ln_2.bias"]))


def oracle_image(sd, cfg, img):
    """img [3,R,R] -> [1+G*G, D] (global, then MaskCLIP patches row-major)."""
    P, G, W = cfg.vision_patch_size, cfg.grid_size, cfg.vision_width
    wconv = sd["visual.conv1.weight"].reshape(W, -1)
    toks = [sd["visual.class_embedding"]]
    for r in range(G):
        for c in range(G):
            toks.append(wconv @ img[:, r * P:(r + 1) * P, c * P:(c + 1) * P].reshape(-1))
    x = torch.stack(toks) + sd["visual.positional_embedding"]
    x = _ln(x, sd["visual.ln_pre.weight"], sd["visual.ln_pre.bias"])
    for i in range(cfg.vision_layers - 1):
        x = _block(sd, f"visual.transformer.resblocks.{i}.", x, cfg.vision_heads)
    p = f"visual.transformer.resblocks.{cfg.vision_layers - 1}."
    glob = _block(sd, p, x, cfg.vision_heads)[0:1]
    dense = []
    wv = sd[p + "attn.in_proj_weight"][2 * W:]
    bv = sd[p + "attn.in_proj_bias"][2 * W:]
    for t in range(1, x.shape[0]):
        xt = x[t]
        v = _ln(xt, sd[p + "ln_1.weight"], sd[p + "ln_1.bias"]) @ wv.T + bv
        v = xt + v @ sd[p + "attn.out_proj.weight"].T + sd[p + "attn.out_proj.bias"]
        v = v + _mlp(sd, p, _ln(v, sd[p + "ln_2.weight"], sd[p + "ln_2.bias"]))
        dense.append(v)
    y = torch.cat([glob, torch.stack(dense)])
    return _ln(y, sd["visual.ln_post.weight"], sd["visual.ln_post.bias"]) @ sd["visual.proj"]


def oracle_text(sd, cfg, ids):
    x = sd["token_embedding.weight"][torch.tensor(ids)] + sd["positional_embedding"]
    for i in range(cfg.text_layers):
        x = _block(sd, f"transformer.resblocks.{i}.", x, cfg.text_heads, causal=True)
    x = _ln(x, sd["ln_final.weight"], sd["ln_final.bias"])
    return x[int(np.argmax(ids))] @ sd["text_projection"]


def f64(model):
    return {k: v.detach().double() for k, v in model.state_dict().items()}


class ModelTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.cfg = scm.preset("tiny")
        cls.model = mtm.make_model(cls.cfg, 7)
        cls.module = scm.script(mtm.make_model(cls.cfg, 7))
        cls.sd = f64(cls.model)

    def test_vit_b32_state_dict_matches_committed_list(self):
        with open(os.path.join(REPO, "components/clip/vit_b32_params.txt")) as f:
            committed = [ln.strip() for ln in f if ln.strip() and not ln.startswith("#")]
        got = scm.param_lines(list(scm.expected_shapes(scm.preset("vit-b-32")).items()))
        self.assertEqual(got, committed)

    def test_image_dense_matches_oracle(self):
        g = torch.Generator().manual_seed(3)
        imgs = torch.randn(2, 3, 224, 224, generator=g)
        with torch.inference_mode():
            eager = self.model.encode_image_dense(imgs)
            scripted = self.module.encode_image_dense(imgs)
            glob = self.model.encode_image(imgs)
        self.assertEqual(tuple(eager.shape), (2, 50, 32))
        for b in range(2):
            ref = oracle_image(self.sd, self.cfg, imgs[b].double()).float()
            self.assertLess((eager[b] - ref).abs().max().item(), 1e-4)
            self.assertLess((scripted[b] - ref).abs().max().item(), 1e-4)
        self.assertLess((eager[:, 0] - glob).abs().max().item(), 1e-5)
        # global and dense rows are different things
        self.assertGreater((eager[:, 0] - eager[:, 1:].mean(1)).abs().max().item(), 1e-3)

    def test_text_matches_oracle_and_eot_pooling(self):
        t = mtm.TEXTS
        with torch.inference_mode():
            out = {k: self.module.encode_text(torch.tensor([v]))[0] for k, v in t.items()}
        for k, ids in t.items():
            ref = oracle_text(self.sd, self.cfg, ids).float()
            self.assertLess((out[k] - ref).abs().max().item(), 1e-4, k)
        self.assertLess((out["a_photo_of_a_cat"] -
                         out["a_photo_of_a_cat_junk_after_eot"]).abs().max().item(), 1e-6)
        self.assertGreater((out["a_photo_of_a_cat"] - out["a_photo_of_a"]).abs().max().item(),
                           1e-3)

    def test_bad_inputs_raise(self):
        with self.assertRaises(Exception):
            self.module.encode_image_dense(torch.zeros(1, 3, 200, 200))
        with self.assertRaises(Exception):
            self.module.encode_text(torch.zeros(1, 10, dtype=torch.long))

    def test_attributes(self):
        m = self.module
        self.assertEqual((m.sage_clip_format, m.feature_type, m.grid_size, m.patch_size,
                          m.input_resolution, m.embed_dim, m.context_length),
                         (1, "maskclip_dense", 7, 32, 224, 32, 77))


class ConvertTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name
        self.cfg = scm.preset("tiny")

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.d, name)

    def convert(self, sd):
        return co.convert_state_dict(sd, self.cfg, "t")

    def test_state_dict_and_jit_archive_round_trip_bit_exact(self):
        model = mtm.make_model(self.cfg, 5)
        sd = model.state_dict()
        torch.save(sd, self.path("sd.pt"))
        arch = torch.jit.script(mtm.OpenAIStyleArchive(mtm.make_model(self.cfg, 5)).eval())
        arch.half()
        torch.jit.save(arch, self.path("jit.pt"))
        self.assertIn("input_resolution", arch.state_dict())
        for src in ("sd.pt", "jit.pt"):
            co.convert_file(self.path(src), self.path("out.pt"), "tiny", "mid")
            m = torch.jit.load(self.path("out.pt"))
            self.assertEqual(m.model_id, "mid")
            got = m.state_dict()
            self.assertEqual(sorted(got), sorted(sd))
            for k in sd:
                self.assertTrue(torch.equal(got[k], sd[k]), f"{src}: {k}")
        # open_clip training checkpoint: {"state_dict": {"module." + key: ...}}
        torch.save({"epoch": 3, "state_dict": {"module." + k: v for k, v in sd.items()}},
                   self.path("oc.pt"))
        co.convert_file(self.path("oc.pt"), self.path("out2.pt"), "tiny")
        self.assertTrue(torch.equal(torch.jit.load(self.path("out2.pt")).state_dict()[
            "visual.proj"], sd["visual.proj"]))

    def test_key_errors_are_listed(self):
        sd = dict(mtm.make_model(self.cfg, 5).state_dict())
        bad = dict(sd)
        del bad["visual.proj"]
        bad["visual.extra"] = torch.zeros(3)
        bad["ln_final.weight"] = torch.zeros(65)
        bad["input_resolution"] = torch.tensor(336)
        with self.assertRaises(co.ConversionError) as e:
            self.convert(bad)
        msg = str(e.exception)
        for s in ("missing keys: visual.proj", "unexpected keys: visual.extra",
                  "ln_final.weight: checkpoint [65], preset [64]", "input_resolution = 336"):
            self.assertIn(s, msg)

    def test_file_errors(self):
        with self.assertRaisesRegex(co.ConversionError, "no such file"):
            co.load_checkpoint(self.path("missing.pt"))
        with open(self.path("garbage.pt"), "wb") as f:
            f.write(b"this is not a checkpoint" * 100)
        with self.assertRaisesRegex(co.ConversionError, "neither a TorchScript archive"):
            co.load_checkpoint(self.path("garbage.pt"))
        torch.save([1, 2, 3], self.path("list.pt"))
        with self.assertRaisesRegex(co.ConversionError, "not a state_dict"):
            co.load_checkpoint(self.path("list.pt"))
        self.assertEqual(co.main([self.path("missing.pt"), self.path("o.pt"), "--preset",
                                  "tiny"]), 1)

    def test_gelu_activation_changes_outputs(self):
        sd = mtm.make_model(self.cfg, 5).state_dict()
        a = co.convert_state_dict(sd, self.cfg, "q")
        b = co.convert_state_dict(sd, scm.preset("tiny", "gelu"), "g")
        x = torch.randn(1, 3, 224, 224)
        with torch.inference_mode():
            self.assertGreater((a.encode_image_dense(x) - b.encode_image_dense(x)).abs().max()
                               .item(), 1e-4)
        self.assertEqual(b.activation, "gelu")


class PreprocessTest(unittest.TestCase):
    def test_full_frame_equals_torch_antialiased_bicubic(self):
        rng = np.random.default_rng(0)
        for h, w, r in [(480, 640, 224), (100, 90, 224), (224, 224, 224), (300, 500, 64)]:
            f = rng.integers(0, 256, (h, w, 3)).astype(np.uint8)
            a = pr.preprocess(f, (0, 0, w, h), r)
            t = torch.from_numpy(f.astype(np.float64)).permute(2, 0, 1)[None]
            b = F.interpolate(t, size=(r, r), mode="bicubic", antialias=True,
                              align_corners=False)[0].numpy()
            b = (b / 255 - np.array(pr.MEAN)[:, None, None]) / np.array(pr.STD)[:, None, None]
            self.assertLess(np.abs(a - b).max(), 1e-5)

    def test_constant_and_identity(self):
        f = np.full((480, 640, 3), (10, 128, 250), dtype=np.uint8)
        out = pr.preprocess(f, pr.grid_crop(640, 480, "center"), 224)
        for c, v in enumerate((10, 128, 250)):
            self.assertLess(np.abs(out[c] - (v / 255 - pr.MEAN[c]) / pr.STD[c]).max(), 1e-5)
        g = np.random.default_rng(1).integers(0, 256, (224, 224, 3)).astype(np.uint8)
        out = pr.preprocess(g, (0, 0, 224, 224), 224)
        back = out * np.array(pr.STD)[:, None, None] + np.array(pr.MEAN)[:, None, None]
        self.assertLess(np.abs(back * 255 - g.transpose(2, 0, 1)).max(), 1e-3)

    def test_grid_crop(self):
        self.assertEqual(pr.grid_crop(640, 480, "center"), (80.0, 0.0, 480.0, 480.0))
        self.assertEqual(pr.grid_crop(641, 480, "center"), (81.0, 0.0, 480.0, 480.0))
        self.assertEqual(pr.grid_crop(640, 480, "squash"), (0.0, 0.0, 640.0, 480.0))


if __name__ == "__main__":
    unittest.main()
