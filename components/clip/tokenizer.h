// The text tokenizer of openai/CLIP (clip/simple_tokenizer.py), re-implemented (core, no DDS).
//
// Pipeline of encode(text):
//   1. clean_text(): strict UTF-8 decode (invalid input is an error); a small part of ftfy's
//      fix_text (curly quotes U+2018-201B, U+02BC -> ' and U+201C-201F -> ", fullwidth
//      U+FF01-FF5E -> ASCII; nothing else, in particular no NFC: input is taken as NFC);
//      HTML-unescape twice (numeric &#N; &#xH; as Python's html.unescape, named: only
//      amp lt gt quot apos nbsp, others are kept as text); strip; collapse whitespace runs
//      (Python's str.isspace set) to one space; lowercase (Python's str.lower(), Unicode 14,
//      except that capital sigma always becomes U+03C3, never the final form U+03C2).
//   2. split(): the matches of CLIP's regex (PCRE2, UTF|UCP|CASELESS)
//     <\|startoftext\|>|<\|endoftext\|>|'s|'t|'re|'ve|'m|'ll|'d|[\p{L}]+|[\p{N}]|[^\s\p{L}\p{N}]+
//   3. Per match: the literal special tokens give their id; otherwise the UTF-8 bytes map
//      through byte_to_unicode() to base symbols, the last one with "</w>" appended, and the
//      lowest-ranked adjacent pair is merged (every non-overlapping occurrence, left to
//      right) until no adjacent pair has a rank.
//
// Vocabulary (ids): 0-255 the byte symbols in byte_to_unicode() order of the printable bytes
// first (33-126, 161-172, 174-255) then the 68 remapped ones; 256-511 the same with "</w>";
// 512 + i the concatenation of merge i; then <|startoftext|> and <|endoftext|>. The merges
// file (openai's bpe_simple_vocab_16e6.txt.gz, gzip or plain text) has a header line, then
// "a b" lines; merges are lines 1..48894 (kMaxMerges), or all lines after the header when
// there are fewer (so the real file gives 49406 = <|startoftext|>, 49407 = <|endoftext|>).
// When two tokens have the same string the later id wins, as in the Python dict.
//
// An immutable object, cheap to copy (shared state); every const method may be called
// from several threads at once. No per-word cache: a short query takes microseconds.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/result.h"

namespace sage::clip {

inline constexpr size_t kContextLength = 77;  // tokens per text, <|startoftext|>..<|endoftext|>
using ContextTokens = std::array<int32_t, kContextLength>;

// What tokenize() does with a text of more than kContextLength - 2 BPE tokens.
enum class TruncateMode {
  kError,     // return an error naming the token count
  kTruncate,  // keep the first 75 BPE tokens; <|endoftext|> stays last (openai's truncate=True)
};

// byte_to_unicode()[b]: the code point that stands for byte b in the vocabulary (openai's
// bytes_to_unicode): bytes 33-126, 161-172, 174-255 themselves, the other 68 in increasing
// order U+0100 + n.
const std::array<char32_t, 256>& byte_to_unicode();

// Step 1 of the pipeline (UTF-8 in, UTF-8 out). Error on invalid UTF-8 (names the offset).
common::Result<std::string> clean_text(std::string_view text);

class BpeTokenizer {
 public:
  static constexpr size_t kMaxMerges = 48894;  // 49152 - 256 - 2, as openai/CLIP

  // Reads a merges file, gzip-compressed or plain. Errors: unreadable, corrupt or truncated
  // gzip, not UTF-8, a malformed merge line (names the line), no merges.
  static common::Result<BpeTokenizer> load(const std::string& path);
  // The same from the decompressed text; `origin` names it in errors and origin().
  static common::Result<BpeTokenizer> from_merges_text(std::string_view text, std::string origin);

  // Raw BPE ids of clean_text(text), without <|startoftext|>/<|endoftext|>; "" gives [].
  common::Result<std::vector<int32_t>> encode(std::string_view text) const;
  // [sot] + encode(text) + [eot], zero-padded to kContextLength (openai's clip.tokenize).
  common::Result<ContextTokens> tokenize(std::string_view text,
                                         TruncateMode mode = TruncateMode::kError) const;
  // Concatenated token bytes, invalid UTF-8 replaced by U+FFFD (one per maximal invalid
  // subpart, as Python's errors="replace"), then every "</w>" replaced by a space. Every id
  // is decoded, specials and padding included (0 is "!"). Error on an id outside the vocab.
  common::Result<std::string> decode(std::span<const int32_t> ids) const;
  // The regex matches of already cleaned text (step 2). Error on invalid UTF-8.
  common::Result<std::vector<std::string>> split(std::string_view cleaned) const;

  size_t vocab_size() const;  // 512 + merges + 2 (49408 for the real file)
  size_t num_merges() const;
  int32_t sot_id() const;  // <|startoftext|>
  int32_t eot_id() const;  // <|endoftext|>
  const std::string& origin() const;

  struct Impl;  // defined in tokenizer.cc

 private:
  explicit BpeTokenizer(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

}  // namespace sage::clip
