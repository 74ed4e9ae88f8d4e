// The CLIP encoder interface of sage-clip-server (core, no DDS).
//
// An Encoder turns one RGB frame into a grid of L2-normalised patch embeddings plus a global
// image embedding, and a text into an L2-normalised embedding of the same space. Every
// result carries the model identity (model_id) so that a consumer never compares
// embeddings of different models. Backends:
//   - LibTorchEncoder (components/clip/libtorch_encoder.h): a TorchScript CLIP ViT with the
//     MaskCLIP dense head, feature_type "maskclip_dense".
//   - OracleEncoder (sim/oracle/oracle_encoder.h): SIMULATED perception for the simulator,
//     from its instance-id image and ground-truth labels, feature_type "oracle".
//
// Grid geometry: the grid covers the crop rectangle `crop` of the source image; patch
// (row, col) covers x in crop.x + [col, col + 1) * crop.width / cols, likewise for y
// (the PatchEmbeddings_ message convention).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/common/image.h"
#include "components/common/result.h"
#include "components/common/simulated_perception.h"

namespace sage::clip {

// px, in source-image coordinates.
struct CropRect {
  float x = 0, y = 0, width = 0, height = 0;
};

// How a non-square frame becomes the encoder's square input.
enum class CropMode {
  kCenter,  // the largest centred square (CLIP's own resize + centre crop); sides are lost
  kSquash,  // the whole frame, resized anisotropically (nothing lost, objects distorted)
};
std::optional<CropMode> parse_crop_mode(std::string_view s);  // "center" | "squash"
std::string_view to_string(CropMode m);

// The region of a width x height frame that the grid covers under `mode`.
CropRect grid_crop(uint32_t width, uint32_t height, CropMode mode);

struct PatchEmbeddings {
  std::string model_id;      // e.g. "ViT-B/32@openai", "oracle-v1"
  std::string feature_type;  // "maskclip_dense" | "oracle"
  uint32_t rows = 0, cols = 0, dim = 0;
  uint32_t image_width = 0, image_height = 0;  // px, source frame
  CropRect crop;                               // px, source frame
  std::vector<float> global;                   // dim values, L2-normalised
  std::vector<float> patches;                  // rows*cols*dim, row-major (row, col, dim)

  std::span<const float> patch(uint32_t row, uint32_t col) const {
    return {patches.data() + (static_cast<size_t>(row) * cols + col) * dim, dim};
  }
  // Sizes consistent, every value finite, every vector of unit length (+-1e-3).
  common::Status validate() const;
};

struct TextEmbedding {
  std::string model_id;
  std::string text;
  std::vector<float> embedding;  // dim values, L2-normalised
};

// Side information that only a simulator has. Real encoders ignore it; the oracle needs
// `instance` (and uses `camera_position_m` for its distance falloff when set).
using SimulatedPerception = common::SimulatedPerception;

class Encoder {
 public:
  virtual ~Encoder() = default;
  virtual const std::string& model_id() const = 0;
  virtual std::string_view backend() const = 0;       // "libtorch-cpu", "libtorch-cuda", "oracle"
  virtual std::string_view feature_type() const = 0;  // as PatchEmbeddings::feature_type
  virtual uint32_t dim() const = 0;
  // Whether encode_image() needs SimulatedPerception (the oracle).
  virtual bool needs_simulated_perception() const { return false; }
  // `rgb` must be rgb8 or bgr8. Errors (wrong encoding, missing side information, a
  // backend failure) are returned, never thrown.
  virtual common::Result<PatchEmbeddings> encode_image(const common::Image& rgb,
                                                       const SimulatedPerception* sim) = 0;
  virtual common::Result<TextEmbedding> encode_text(std::string_view text) = 0;
};

// In place; false (and the vector untouched) when its norm is zero or not finite.
bool l2_normalize(std::span<float> v);
// Dot product of two equally long vectors (= cosine for unit vectors).
float dot(std::span<const float> a, std::span<const float> b);

}  // namespace sage::clip
