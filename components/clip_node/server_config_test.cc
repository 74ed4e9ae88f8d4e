#include "components/clip_node/server_config.h"

#include "components/common/config.h"

#include <string>

#include <gtest/gtest.h>

namespace sage::clip {
namespace {

TEST(ClipServerConfig, LoadsYamlAndRejectsUnknownKeys) {
  auto c = common::load_config_from_string<ClipServerConfig>(
      "backend: oracle\ninput: compressed\nframes: {rate_hz: 1.5, queue_depth: 3}\n"
      "oracle: {seed: 4}\n");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->backend, "oracle");
  EXPECT_EQ(c->input, "compressed");
  EXPECT_DOUBLE_EQ(c->frames.rate_hz, 1.5);
  EXPECT_EQ(c->frames.queue_depth, 3u);
  auto bad = common::load_config_from_string<ClipServerConfig>("frames: {rate: 2}\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("rate"), std::string::npos) << bad.error().message;
  EXPECT_FALSE(common::load_config_from_string<ClipServerConfig>("backend: onnx\n").ok());
  EXPECT_FALSE(common::load_config_from_string<ClipServerConfig>("input: h264\n").ok());
}

TEST(ClipServerConfig, MakesTheNamedEncoderOrSaysWhyNot) {
  ClipServerConfig c;
  c.backend = "oracle";
  auto o = make_encoder(c);
#ifdef SAGE_HAVE_ORACLE
  ASSERT_TRUE(o.ok()) << o.error().message;
  EXPECT_EQ((*o)->backend(), "oracle");
  EXPECT_TRUE((*o)->needs_simulated_perception());
#else
  EXPECT_FALSE(o.ok());
#endif
  c.backend = "libtorch";
  auto no_vocab = make_encoder(c);
  ASSERT_FALSE(no_vocab.ok());
  EXPECT_NE(no_vocab.error().message.find("vocab"), std::string::npos);
  c.vocab_path = "/nonexistent/vocab.txt.gz";
  auto bad_vocab = make_encoder(c);
  ASSERT_FALSE(bad_vocab.ok());
  EXPECT_NE(bad_vocab.error().message.find("tokenizer"), std::string::npos);
  c.vocab_path = std::string(SAGE_SHARED_DATA_DIR) + "/clip/bpe_simple_vocab_16e6.txt.gz";
  c.libtorch.model_path = "/nonexistent/model.pt";
  auto no_model = make_encoder(c);
  ASSERT_FALSE(no_model.ok());
  // With the vocabulary present the model is the problem; without it, the vocabulary.
  EXPECT_TRUE(no_model.error().message.find("model.pt") != std::string::npos ||
              no_model.error().message.find("tokenizer") != std::string::npos)
      << no_model.error().message;
}

}  // namespace
}  // namespace sage::clip
