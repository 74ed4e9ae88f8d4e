// LibTorchEncoder: the real CLIP encoder, a TorchScript CLIP ViT with the MaskCLIP dense head
// run by LibTorch (core, no DDS; torch stays behind a pimpl, out of this header).
//
// The module is made by tools/clip/convert_openai.py (real weights) or
// tools/clip/make_test_model.py (seeded random weights for tests); its interface
// (tools/clip/sage_clip_model.py):
//   encode_image_dense([B,3,R,R] CLIP-normalised float) -> [B, 1+G*G, D]: row 0 global,
//       rows 1.. the G x G patches row-major (MaskCLIP value path + residual + MLP in the
//       last block); encode_text([B,77] int64) -> [B, D]; neither normalised;
//   attributes sage_clip_format (1), model_id, feature_type ("maskclip_dense"), dense_head,
//       input_resolution, patch_size, grid_size, embed_dim, context_length (77), vocab_size.
// create() checks all of them and runs one image and one text (shapes, finite values), so a
// missing file, a non-TorchScript file, openai's unconverted archive or a wrong module is an
// Error, never a crash (c10::Error is caught everywhere).
//
// encode_image: preprocess (components/clip/preprocess.h, crop of clip::grid_crop for
// crop_mode) -> encode_image_dense -> global / patches split -> L2-normalised rows ->
// PatchEmbeddings (rows = cols = grid_size, crop geometry of the frame).
// encode_text: the TokenizeFn given to create() (the BPE tokenizer, wired by the caller)
// -> encode_tokens. Without a tokenizer encode_text returns an Error.
//
// Threads: torch::set_num_threads(intra_op_threads) and OpenBLAS's
// openblas_set_num_threads(blas_threads) (found with dlsym; 0 leaves it) are PROCESS-WIDE:
// the last create() wins. On a 2-core machine 1 intra-op thread + 2 OpenBLAS threads is the
// fastest (oversubscribing both is ~2x slower). An encoder is not thread-safe: use one per
// thread or serialise calls.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "components/clip/encoder.h"
#include "components/common/config_fwd.h"
#include "components/common/image.h"
#include "components/common/result.h"

namespace sage::clip {

// Text -> [49406, ids..., 49407, 0...] (CLIP's 77-token context), e.g.
// BpeTokenizer::tokenize (its ContextTokens is this std::array).
using TokenizeFn = std::function<common::Result<std::array<int32_t, 77>>(std::string_view)>;

struct LibTorchConfig {
  std::string model_path;            // TorchScript module from tools/clip/convert_openai.py
  std::string device = "cpu";        // "cpu" | "cuda" | "cuda:<index>" (needs a CUDA LibTorch)
  std::string crop_mode = "center";  // "center" | "squash" (clip::CropMode)
  int intra_op_threads = 1;          // torch::set_num_threads (process-wide)
  int blas_threads = 2;              // openblas_set_num_threads (process-wide); 0 = leave as is
  int max_batch = 8;                 // images / texts per module call in the batch methods
};
void declare_config(LibTorchConfig& c, common::ConfigDeclarer& d);

// The module's attributes.
struct ClipModelInfo {
  std::string model_id, feature_type, dense_head, activation;
  uint32_t input_resolution = 0, patch_size = 0, grid_size = 0, embed_dim = 0;
  uint32_t context_length = 0, vocab_size = 0;
};

class LibTorchEncoder final : public Encoder {
 public:
  static common::Result<std::unique_ptr<LibTorchEncoder>> create(const LibTorchConfig& config,
                                                                 TokenizeFn tokenize = {});
  ~LibTorchEncoder() override;
  LibTorchEncoder(const LibTorchEncoder&) = delete;
  LibTorchEncoder& operator=(const LibTorchEncoder&) = delete;

  const std::string& model_id() const override;
  std::string_view backend() const override;  // "libtorch-cpu" | "libtorch-cuda"
  std::string_view feature_type() const override;
  uint32_t dim() const override;
  // `sim` is ignored. rgb8 or bgr8.
  common::Result<PatchEmbeddings> encode_image(const common::Image& rgb,
                                               const SimulatedPerception* sim) override;
  common::Result<TextEmbedding> encode_text(std::string_view text) override;

  // Several frames / texts, max_batch per module call; the first error fails the call.
  common::Result<std::vector<PatchEmbeddings>> encode_images(std::span<const common::Image> frames);
  common::Result<std::vector<TextEmbedding>> encode_texts(std::span<const std::string> texts);

  // An already preprocessed input (3*R*R floats, CHW, CLIP-normalised): the result has
  // image_width = image_height = R and crop = the whole input.
  common::Result<PatchEmbeddings> encode_image_tensor(std::span<const float> chw);
  // context_length ids, each in [0, vocab_size); pooled at the first largest id (EOT).
  // TextEmbedding::text is left empty.
  common::Result<TextEmbedding> encode_tokens(std::span<const int32_t> ids);

  const ClipModelInfo& info() const;
  CropMode crop_mode() const;
  // "torch 1.13.0, device cpu, intra-op threads 1, OpenBLAS 2 threads" (for the start-up log).
  std::string runtime_info() const;
  // "name d0xd1x..." ("scalar" for 0-d) of every parameter, sorted by name: the format of
  // components/clip/vit_b32_params.txt (tools/clip/print_params.py).
  std::vector<std::string> parameter_list() const;

 private:
  struct Impl;
  explicit LibTorchEncoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Sets OpenBLAS's thread count if OpenBLAS is the loaded BLAS; returns the count it reports
// afterwards, or an Error naming the problem (symbol not found: another BLAS, e.g. the
// reference BLAS, which is ~30x slower for CLIP).
common::Result<int> set_openblas_threads(int threads);

}  // namespace sage::clip
