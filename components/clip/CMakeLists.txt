# CLIP for sage-clip-server (all core, no DDS):
#   sage_clip             the Encoder interface, grid geometry, serving policy
#   sage_clip_tokenizer   openai CLIP's BPE tokenizer (PCRE2, zlib)
#   sage_clip_preprocess  frame -> CLIP input (crop, antialiased bicubic, normalisation)
#   sage_clip_libtorch    LibTorchEncoder: TorchScript CLIP ViT with the MaskCLIP dense head
sage_library(NAME sage_clip CORE
  SOURCES encoder.cc serving.cc frame_sync.cc
  DEPS sage_common Eigen3::Eigen)

sage_test(NAME clip_test
  SOURCES serving_test.cc frame_sync_test.cc
  DEPS sage_clip)

find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCRE2 REQUIRED IMPORTED_TARGET libpcre2-8)
sage_library(NAME sage_clip_tokenizer CORE
  SOURCES tokenizer.cc
  DEPS sage_common PkgConfig::PCRE2 ZLIB::ZLIB)
sage_test(NAME clip_tokenizer_test
  SOURCES tokenizer_test.cc
  DEPS sage_clip_tokenizer)

sage_library(NAME sage_clip_preprocess CORE
  SOURCES preprocess.cc
  DEPS sage_clip)

# Torch's imported target puts its headers on -isystem, so our -Werror flags do not apply
# to them; libtorch_encoder.h itself does not include torch (pimpl).
sage_library(NAME sage_clip_libtorch CORE
  SOURCES libtorch_encoder.cc
  DEPS sage_clip sage_clip_preprocess torch ${CMAKE_DL_LIBS})

sage_test(NAME clip_preprocess_test
  SOURCES preprocess_test.cc
  DEPS sage_clip_preprocess)
target_compile_definitions(clip_preprocess_test PRIVATE ${SAGE_CLIP_DEFS})

# Parity tests on the tiny preset (7x7 grid, D = 32; ~40 MB of generated files)...
sage_test(NAME clip_libtorch_test
  SOURCES libtorch_encoder_test.cc
  DEPS sage_clip_libtorch nlohmann_json::nlohmann_json)
target_compile_definitions(clip_libtorch_test PRIVATE ${SAGE_CLIP_DEFS})
# ...and once at the full ViT-B/32 size (~600 MB generated, ~1 min, ~1 GB RAM per test).
sage_test(NAME clip_libtorch_full_test
  SOURCES libtorch_encoder_test.cc
  DEPS sage_clip_libtorch nlohmann_json::nlohmann_json
  LABELS full_size)
target_compile_definitions(clip_libtorch_full_test PRIVATE ${SAGE_CLIP_DEFS}
  SAGE_CLIP_FULL_SIZE_TEST=1)

# tools/clip against a float64 oracle; exit 77 (skipped) without python3-torch.
add_test(NAME clip_tools_py_test
  COMMAND ${SAGE_TORCH_PYTHON} -B ${SAGE_ROOT_DIR}/tools/clip/sage_clip_test.py)
set_tests_properties(clip_tools_py_test PROPERTIES LABELS unit TIMEOUT 300 SKIP_RETURN_CODE 77)

# sage-clip-server's configuration and encoder factory (libtorch + the simulation oracle):
# components/clip_node, where the encoders are composed (it includes sim/oracle).
