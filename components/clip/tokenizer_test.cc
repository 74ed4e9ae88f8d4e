// Tests of the CLIP BPE tokenizer (components/clip/tokenizer.h).
//
// Oracles: a hand-worked synthetic merges file (expected ids derived by hand from the
// rules), OracleBpe below (a string-based restatement of openai's bpe(): symbols are strings,
// ranks a std::map, every pair re-collected each round) on random merges and random words,
// glibc's towlower_l in C.UTF-8 for the lowercase table, and, with the real vocabulary,
// kGoldens: ids of 334 phrases computed by an independent stdlib-only Python 3.11 reference
// (Python's html.unescape, str.lower, str.isspace, unicodedata categories for \p{L}/\p{N},
// string/dict BPE as openai's simple_tokenizer.py). Its first four rows are also openai's
// published examples ("a photo of a cat" from the notes; "a diagram", "a dog", "a cat" from
// openai/CLIP's README). Phrases avoid what the C++ side documents as different (named
// entities beyond amp/lt/gt/quot/apos/nbsp, non-NFC input, a word-final capital sigma).
#include "components/clip/tokenizer.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <locale.h>
#include <wctype.h>
#include <zlib.h>

namespace sage::clip {
namespace {

namespace fs = std::filesystem;
using Ids = std::vector<int32_t>;

const std::string kRealVocab = SAGE_SHARED_DATA_DIR "/clip/bpe_simple_vocab_16e6.txt.gz";

std::string utf8(char32_t cp) {
  std::string out;
  if (cp < 0x80) {
    out.push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
  return out;
}

// ---- OracleBpe: test-only, deliberately naive ------------------------------------------
class OracleBpe {
 public:
  explicit OracleBpe(const std::string& merges_text) {
    std::vector<std::string> lines;
    size_t begin = 0;
    for (;;) {
      const size_t end = merges_text.find('\n', begin);
      lines.push_back(merges_text.substr(begin, end == std::string::npos ? end : end - begin));
      if (end == std::string::npos) break;
      begin = end + 1;
    }
    if (!lines.empty() && lines.back().empty()) lines.pop_back();
    // Byte symbols exactly as the notes describe them.
    std::vector<int> printable, other;
    for (int b = 0; b < 256; ++b) {
      const bool p = (b >= 33 && b <= 126) || (b >= 161 && b <= 172) || (b >= 174 && b <= 255);
      (p ? printable : other).push_back(b);
    }
    for (const int b : printable)
      byte_symbol_[static_cast<size_t>(b)] = utf8(static_cast<char32_t>(b));
    for (size_t n = 0; n < other.size(); ++n) {
      byte_symbol_[static_cast<size_t>(other[n])] = utf8(static_cast<char32_t>(0x100 + n));
    }
    for (const int b : printable) vocab_.push_back(byte_symbol_[static_cast<size_t>(b)]);
    for (const int b : other) vocab_.push_back(byte_symbol_[static_cast<size_t>(b)]);
    for (size_t k = 0; k < 256; ++k) vocab_.push_back(vocab_[k] + "</w>");
    for (size_t i = 1; i < lines.size() && i <= 48894; ++i) {
      const size_t sp = lines[i].find(' ');
      const std::string a = lines[i].substr(0, sp), b = lines[i].substr(sp + 1);
      ranks_[{a, b}] = static_cast<int>(i - 1);
      vocab_.push_back(a + b);
    }
    vocab_.push_back("<|startoftext|>");
    vocab_.push_back("<|endoftext|>");
    for (size_t k = 0; k < vocab_.size(); ++k) encoder_[vocab_[k]] = static_cast<int32_t>(k);
  }

  // One regex match (raw UTF-8).
  Ids encode_word(const std::string& word) const {
    if (word == "<|startoftext|>" || word == "<|endoftext|>") return {encoder_.at(word)};
    std::vector<std::string> w;
    for (const char c : word) w.push_back(byte_symbol_[static_cast<unsigned char>(c)]);
    w.back() += "</w>";
    while (w.size() > 1) {
      std::set<std::pair<std::string, std::string>> pairs;
      for (size_t i = 0; i + 1 < w.size(); ++i) pairs.insert({w[i], w[i + 1]});
      const std::pair<std::string, std::string>* best = nullptr;
      int best_rank = 0;
      for (const auto& p : pairs) {
        const auto it = ranks_.find(p);
        if (it != ranks_.end() && (best == nullptr || it->second < best_rank)) {
          best = &p;
          best_rank = it->second;
        }
      }
      if (best == nullptr) break;
      std::vector<std::string> merged;
      for (size_t i = 0; i < w.size();) {
        if (i + 1 < w.size() && w[i] == best->first && w[i + 1] == best->second) {
          merged.push_back(w[i] + w[i + 1]);
          i += 2;
        } else {
          merged.push_back(w[i++]);
        }
      }
      w = std::move(merged);
    }
    Ids ids;
    for (const auto& s : w) ids.push_back(encoder_.at(s));
    return ids;
  }

  size_t vocab_size() const { return vocab_.size(); }

 private:
  std::array<std::string, 256> byte_symbol_;
  std::vector<std::string> vocab_;
  std::map<std::string, int32_t> encoder_;
  std::map<std::pair<std::string, std::string>, int> ranks_;
};

// ---- fixtures ----------------------------------------------------------------------------

// Ranks and ids (printable byte b has id b - 33, its "</w>" form b - 33 + 256):
//   0 "a b"=512  1 "ab c</w>"=513  2 "c c"=514  3 "cc c"=515  4 "h e"=516  5 "l l"=517
//   6 "he ll"=518  7 "hell o</w>"=519  8 "a a"=520  9 "b c"=521  10 "y z"=522  11 "x y"=523
//   12 "x yz"=524  13 "xy z"=525 (same string "xyz" as 12: the later id wins)
//   14 "xyz q</w>"=526; <|startoftext|> 527, <|endoftext|> 528.
constexpr std::string_view kSyntheticMerges =
    "#version: synthetic test merges\n"
    "a b\nab c</w>\nc c\ncc c\nh e\nl l\nhe ll\nhell o</w>\na a\nb c\ny z\nx y\nx yz\nxy z\n"
    "xyz q</w>\n";

BpeTokenizer synthetic() {
  auto t = BpeTokenizer::from_merges_text(kSyntheticMerges, "synthetic");
  EXPECT_TRUE(t.ok()) << (t.ok() ? "" : t.error().message);
  return std::move(t).value();
}

std::string read_gz(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) return {};
  std::string out;
  char buf[1 << 15];
  int n = 0;
  while ((n = gzread(f, buf, sizeof(buf))) > 0) out.append(buf, static_cast<size_t>(n));
  gzclose(f);
  return out;
}

bool have_real_vocab() { return fs::exists(kRealVocab); }
#define SKIP_WITHOUT_REAL_VOCAB()                                           \
  if (!have_real_vocab()) {                                                 \
    GTEST_SKIP() << "the CLIP vocabulary " << kRealVocab                    \
                 << " is absent (reference data is not in the repository)"; \
  }

const BpeTokenizer& real() {
  static const BpeTokenizer t = [] {
    auto r = BpeTokenizer::load(kRealVocab);
    if (!r.ok()) ADD_FAILURE() << r.error().message;
    return std::move(r).value();
  }();
  return t;
}

// A per-test scratch directory, removed on destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("sage_clip_tokenizer_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void write_file(const std::string& path, std::string_view data) {
  std::ofstream(path, std::ios::binary)
      .write(data.data(), static_cast<std::streamsize>(data.size()));
}
std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string out;
  char buf[4096];
  while (in.read(buf, sizeof(buf)) || in.gcount() > 0)
    out.append(buf, static_cast<size_t>(in.gcount()));
  return out;
}
void write_gz(const std::string& path, std::string_view data) {
  gzFile f = gzopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(gzwrite(f, data.data(), static_cast<unsigned>(data.size())),
            static_cast<int>(data.size()));
  ASSERT_EQ(gzclose(f), Z_OK);
}

Ids encode_ok(const BpeTokenizer& t, std::string_view text) {
  auto r = t.encode(text);
  EXPECT_TRUE(r.ok()) << text << ": " << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : Ids{};
}
std::vector<std::string> split_ok(const BpeTokenizer& t, std::string_view text) {
  auto r = t.split(text);
  EXPECT_TRUE(r.ok()) << text << ": " << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : std::vector<std::string>{};
}
std::string clean_ok(std::string_view text) {
  auto r = clean_text(text);
  EXPECT_TRUE(r.ok()) << text << ": " << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : std::string{};
}
std::string decode_ok(const BpeTokenizer& t, const Ids& ids) {
  auto r = t.decode(ids);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : std::string{};
}
// What decode(encode(x)) must give: every regex match of the cleaned text plus a space (the
// "</w>" of its last symbol); the special tokens have no "</w>".
std::string words_with_spaces(const BpeTokenizer& t, std::string_view text) {
  std::string out;
  for (const auto& w : split_ok(t, clean_ok(text))) {
    out += w;
    if (w != "<|startoftext|>" && w != "<|endoftext|>") out += ' ';
  }
  return out;
}
ContextTokens padded(std::initializer_list<int32_t> ids) {
  ContextTokens out{};
  std::copy(ids.begin(), ids.end(), out.begin());
  return out;
}

struct Golden {
  const char* text;
  Ids ids;
};
// clang-format off
const Golden kGoldens[] = {
    {"a photo of a cat", {320, 1125, 539, 320, 2368}},
    {"a diagram", {320, 22697}},
    {"a dog", {320, 1929}},
    {"a cat", {320, 2368}},
    {"chair", {4269}},
    {"armchair", {45757}},
    {"a chair", {320, 4269}},
    {"an armchair", {550, 45757}},
    {"a red sofa in the living room", {320, 736, 15723, 530, 518, 2815, 1530}},
    {"the kitchen table", {518, 4485, 2175}},
    {"a potted plant next to the window", {320, 48581, 3912, 1131, 531, 518, 4879}},
    {"television", {8608}},
    {"tv", {1583}},
    {"refrigerator", {36662}},
    {"fridge", {13491}},
    {"microwave oven", {24240, 12579}},
    {"bathtub", {39942}},
    {"toilet", {11071}},
    {"sink", {14551}},
    {"bed", {2722}},
    {"bedside lamp", {47473, 10725}},
    {"bookshelf", {34821}},
    {"book shelf", {1116, 10955}},
    {"laptop", {10464}},
    {"desk", {6550}},
    {"office chair", {2171, 4269}},
    {"dining table with four chairs", {8658, 2175, 593, 2721, 12033}},
    {"a staircase", {320, 22777}},
    {"stairs", {9577}},
    {"door", {2489}},
    {"doorway", {46575}},
    {"window", {4879}},
    {"fire extinguisher", {1769, 38567, 4510}},
    {"backpack", {14894}},
    {"umbrella", {17143}},
    {"teddy bear", {11798, 4298}},
    {"hair drier", {2225, 39877}},
    {"toothbrush", {36841}},
    {"A PHOTO OF A CAT", {320, 1125, 539, 320, 2368}},
    {"ReD SoFa", {736, 15723}},
    {"Living Room", {2815, 1530}},
    {"TV", {1583}},
    {"LCD TV", {21356, 1583}},
    {"3 chairs", {274, 12033}},
    {"room 101", {1530, 272, 271, 272}},
    {"1.5 m", {272, 269, 276, 332}},
    {"2x4", {273, 343, 275}},
    {"version 2.0.1", {3273, 273, 269, 271, 269, 272}},
    {"2024", {273, 271, 273, 275}},
    {"100%", {272, 271, 271, 260}},
    {"$100", {259, 272, 271, 271}},
    {"#1", {258, 272}},
    {"½ cup", {33613, 1937}},
    {"① item", {158, 239, 510, 8532}},
    {"٣ كتب", {149, 352, 33499, 18197, 35330}},
    {"007", {271, 271, 278}},
    {"3d printer", {274, 323, 14521}},
    {"mp3 player", {1246, 274, 2477}},
    {"covid-19", {622, 9284, 268, 272, 280}},
    {"hello, world!", {3306, 267, 1002, 256}},
    {"!!!", {995}},
    {"...", {678}},
    {"?!", {2835}},
    {"a/b", {320, 270, 321}},
    {"(red)", {263, 736, 264}},
    {"[blue]", {314, 1746, 316}},
    {"{green}", {346, 1901, 348}},
    {"foo-bar", {23435, 268, 2411}},
    {"semi;colon", {6684, 282, 29050}},
    {"e-mail", {324, 268, 2614}},
    {"c++", {322, 19056}},
    {"c#", {322, 258}},
    {"@home", {287, 1137}},
    {"a_b", {320, 318, 321}},
    {"~tilde~", {349, 6124, 654, 349}},
    {"x = y + z", {343, 284, 344, 266, 345}},
    {"<tag>", {283, 3640, 285}},
    {"a.b.c", {320, 269, 321, 269, 322}},
    {"50/50", {276, 271, 270, 276, 271}},
    {"--", {2432}},
    {"it's", {585, 568}},
    {"don't", {847, 713}},
    {"we're", {649, 982}},
    {"they've", {889, 1200}},
    {"i'm", {328, 880}},
    {"you'll", {592, 1342}},
    {"he'd", {797, 1896}},
    {"'tis", {713, 533}},
    {"rock'n'roll", {2172, 262, 333, 262, 3341}},
    {"o'clock", {334, 262, 6716}},
    {"IT'S", {585, 568}},
    {"DON'T", {847, 713}},
    {"the kid’s toy", {518, 3551, 568, 5988}},
    {"“quoted”", {257, 27706, 257}},
    {"it''s", {585, 8445, 338}},
    {"'s", {568}},
    {"''", {8445}},
    {"café", {15304}},
    {"naïve", {1097, 35689, 563}},
    {"über", {6522, 1516}},
    {"niño", {697, 16574}},
    {"straße", {1894, 127, 253, 324}},
    {"ΑΘΗΝΑ", {138, 109, 138, 116, 138, 115, 138, 121, 138, 365}},
    {"МОСКВА", {38018, 13506, 23669, 27152, 39813, 27080}},
    {"東京タワー", {48338, 21078, 105, 34941, 2429, 107, 30391}},
    {"서울", {15074, 250, 18541, 372}},
    {"🙂 emoji", {14860, 16327}},
    {"😀😀", {34503}},
    {"a😀b", {320, 7334, 321}},
    {"İstanbul", {328, 16384, 11231}},
    {"Ångström", {23176, 10352, 807, 7255, 332}},
    {"été", {3459, 39694}},
    {"žába", {129, 122, 7261, 1792}},
    {"łódź", {40419, 8891, 67, 129, 374}},
    {"¿qué?", {17133, 666, 4166, 286}},
    {"¡hola!", {10830, 28724, 256}},
    {"ＡＢＣ fullwidth", {5334, 9407, 23571}},
    {"１２３", {272, 273, 274}},
    {"&amp;", {261}},
    {"tom &amp; jerry", {2435, 261, 9164}},
    {"&lt;chair&gt;", {283, 4269, 285}},
    {"&quot;sofa&quot;", {257, 15723, 257}},
    {"&#39;s", {568}},
    {"&#x41;&#66;", {3937}},
    {"&amp;amp;", {261}},
    {"&amp;lt;b&amp;gt;", {283, 321, 285}},
    {"&nbsp;lamp", {10725}},
    {"a&nbsp;b", {320, 321}},
    {"AT&T", {536, 261, 339}},
    {"&apos;quoted&apos;", {262, 27706, 262}},
    {"&#128;5", {6309, 276}},
    {"&#8217;s", {728, 503, 338}},
    {"  a   red\tsofa \n", {320, 736, 15723}},
    {"a\343\200\200chair", {320, 4269}},
    {"\302\240lamp\342\200\203", {10725}},
    {"line\nbreak", {1148, 2568}},
    {"\ttabbed\t", {2648, 2722}},
    {"", {}},
    {" ", {}},
    {"\n\n", {}},
    {"<|startoftext|>", {49406}},
    {"a <|endoftext|> b", {320, 49407, 321}},
    {"<|ENDOFTEXT|>", {49407}},
    {"<|startoftext|>a chair<|endoftext|>", {49406, 320, 4269, 49407}},
    {"<|endoftext", {27, 347, 40786, 4160}},
    {"</w>", {34308, 342, 285}},
    {"a</w>b", {320, 34308, 342, 285, 321}},
    {"the quick brown fox jumps over the lazy dog",
     {518, 3712, 2866, 3240, 18911, 962, 518, 10753, 1929}},
    {"Supercalifragilisticexpialidocious", {1642, 2857, 13093, 2076, 5868, 26850, 835, 639, 38466}},
    {"pneumonoultramicroscopicsilicovolcanoconiosis",
     {28714, 749, 20253, 9800, 535, 532, 1065, 901, 1556, 13697, 9916, 78, 39031, 13903}},
    {"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa",
     {23126, 23126, 23126, 23126, 23126, 23126, 19336}},
    {"zzzzzzzz", {35742, 43103}},
    {"qwxzj", {80, 18192, 89, 329}},
    {"a photo of a cat; a photo of a dog.",
     {320, 1125, 539, 320, 2368, 282, 320, 1125, 539, 320, 1929, 269}},
    {"desk bottle with small and 2", {6550, 5392, 593, 2442, 537, 273}},
    {"knife toilet bottle curtain", {8960, 11071, 5392, 17223}},
    {"cup, desk, of, 🛋\357\270\217, of",
     {1937, 267, 6550, 267, 539, 267, 11306, 233, 1392, 267, 539}},
    {"Large and of computer an window shoe green",
     {3638, 537, 539, 11639, 652, 550, 4879, 7342, 1901}},
    {"VASE\tvase", {20431, 20431}},
    {"-\tSMALL\tbasket", {268, 2442, 10338}},
    {"... living is monitor cup of Rug", {678, 2815, 533, 10198, 1937, 539, 19220}},
    {"fork metal PICTURE", {13700, 4044, 1674}},
    {"bedroom curtain black bag mug ' RADIATOR", {8411, 17223, 1449, 3365, 9722, 262, 39372}},
    {"book, журнал", {1116, 267, 140, 114, 39729, 16370, 22705, 31090, 375}},
    {"spoon there's new blue", {14024, 997, 568, 686, 1746}},
    {"in", {530}},
    {"blanket CUP to - &lt; is Cabinet office", {12878, 1937, 531, 268, 283, 533, 9937, 2171}},
    {"shower  wooden  behind  vase  bed", {7777, 9057, 2403, 20431, 2722}},
    {"phone of δωμάτιο 2 étagère ... kitchen BED",
     {1951, 539, 138, 112, 139, 231, 138, 120, 138, 105, 139, 226, 138, 117, 138, 379, 273, 3459,
      3456, 30272, 678, 4485, 2722}},
    {"( bathtub table clock fridge kitchen metal book",
     {263, 39942, 2175, 6716, 13491, 4485, 4044, 1116}},
    {"a television is desk \" rug it's pillow",
     {320, 8608, 533, 6550, 257, 19220, 585, 568, 12182}},
    {"ÜBER front SINK the", {6522, 1516, 2184, 14551, 518}},
    {"an black front ?", {550, 1449, 2184, 286}},
    {"plant knife ! sofa Plant Bottle fridge Monitor rug",
     {3912, 8960, 256, 15723, 3912, 5392, 13491, 10198, 19220}},
    {"sink MONITOR škola", {14551, 10198, 35621, 74, 3373}},
    {"kitchen über blue BOWL BASKET small ROOM", {4485, 6522, 1516, 1746, 3814, 10338, 2442, 1530}},
    {"?  plate  -  New  armchair  kitchen", {286, 5135, 268, 686, 45757, 4485}},
    {"...  chair  Small  thermostat  box  Is  Shower  front",
     {678, 4269, 2442, 42391, 536, 2063, 533, 7777, 2184}},
    {"Monitor, kitchen, box, radiator, 42nd, book, book",
     {10198, 267, 4485, 267, 2063, 267, 39372, 267, 275, 273, 1764, 267, 1116, 267, 1116}},
    {"CURTAIN", {17223}},
    {"shoe  chair  towel  stove  window  the  television  table",
     {7342, 4269, 15953, 21423, 4879, 518, 8608, 2175}},
    {"fork", {13700}},
    {"keyboard\trug\tPlate\tfront\tdesk\t.\tlaptop\tlamp",
     {13017, 19220, 5135, 2184, 6550, 269, 10464, 10725}},
    {"door, MONITOR, ,, backpack, ..., -, bottle, KNIFE",
     {2489, 267, 10198, 267, 8844, 14894, 267, 42717, 12, 267, 5392, 267, 8960}},
    {"Box  Kitchen  large  Blanket", {2063, 4485, 3638, 12878}},
    {"painting  Of  living  hallway  3.5  1st", {3086, 539, 2815, 26845, 274, 269, 276, 272, 545}},
    {"black  Bathroom  (  42ND  chair  next", {1449, 8470, 263, 275, 273, 1764, 4269, 1131}},
    {"Café monitor next škola pillow phone", {15304, 10198, 1131, 35621, 74, 3373, 12182, 1951}},
    {"radiator, 2, With", {39372, 267, 273, 267, 593}},
    {"carpet", {6922}},
    {"cup bathroom bathroom WINDOW Room", {1937, 8470, 8470, 4879, 1530}},
    {"bag radiator basket ' wooden White", {3365, 39372, 10338, 262, 9057, 1579}},
    {"WOODEN\tclock\tbed\t\"\t42nd", {9057, 6716, 2722, 257, 275, 273, 1764}},
    {"bowl, ,, pillow, behind, spoon", {3814, 267, 8844, 12182, 267, 2403, 267, 14024}},
    {"&#9731;, STOVE, kitchen, Blanket, (, DESK",
     {38972, 267, 21423, 267, 4485, 267, 12878, 267, 7, 267, 6550}},
    {"or\tsofa\tHALLWAY\t42nd\t🛋\357\270\217\tan\tmetal\tKitchen\trug",
     {541, 15723, 26845, 275, 273, 1764, 11306, 233, 1001, 550, 4044, 4485, 19220}},
    {"under  extinguisher  knife  radiator  basket  🛋\357\270\217",
     {1798, 38567, 4510, 8960, 39372, 10338, 11306, 233, 1001}},
    {"on étagère white &#9731; pillow mug bathtub blanket",
     {525, 3459, 3456, 30272, 1579, 1741, 481, 12182, 9722, 39942, 12878}},
    {"old GREEN rug Backpack to", {896, 1901, 19220, 14894, 531}},
    {"blanket  tv  shoe  plate  BEDROOM  .", {12878, 1583, 7342, 5135, 8411, 269}},
    {"LARGE  knife  phone  monitor  kitchen  under  stove",
     {3638, 8960, 1951, 10198, 4485, 1798, 21423}},
    {"near\tdoor\tSMALL\tliving", {2252, 2489, 2442, 2815}},
    {"computer Picture keyboard front an mouse", {11639, 652, 1674, 13017, 2184, 550, 9301}},
    {")\t\"\tradiator\twith\tδωμάτιο\tgarage\tnext",
     {264, 257, 39372, 593, 138, 112, 139, 231, 138, 120, 138, 105, 139, 226, 138, 117, 138, 379,
      8474, 1131}},
    {"thermostat, or, garage, window, knife, red, AN, tv",
     {42391, 536, 267, 541, 267, 8474, 267, 4879, 267, 8960, 267, 736, 267, 550, 267, 1583}},
    {"!  carpet  shelf  television  )", {256, 6922, 10955, 8608, 264}},
    {"BLUE oven metal Armchair backpack in ) bowl under",
     {1746, 12579, 4044, 45757, 14894, 530, 264, 3814, 1798}},
    {"of to 10 fridge Škola", {539, 531, 272, 271, 13491, 35621, 74, 3373}},
    {"curtain And drawer a The", {17223, 537, 23219, 320, 518}},
    {"laptop Bowl SINK blue", {10464, 3814, 14551, 1746}},
    {",, ?, ,, large, White, thermostat, ЖУРНАЛ, television, couch",
     {8844, 41628, 8844, 3638, 267, 1579, 267, 42391, 536, 267, 140, 114, 39729, 16370, 22705,
      31090, 375, 267, 8608, 267, 12724}},
    {"( 3.5 Large Kitchen café white sink", {263, 274, 269, 276, 3638, 4485, 15304, 1579, 14551}},
    {"near GARAGE", {2252, 8474}},
    {"Sofa bathtub \" picture ' mirror laptop bowl café",
     {15723, 39942, 257, 1674, 262, 7220, 10464, 3814, 15304}},
    {"PILLOW  bed  towel  Журнал  book  a  behind  bottle  Fridge",
     {12182, 2722, 15953, 140, 114, 39729, 16370, 22705, 31090, 375, 1116, 320, 2403, 5392,
      13491}},
    {"green &amp; \"", {1901, 261, 257}},
    {"carpet shoe painting Of door Under knife new 🛋\357\270\217",
     {6922, 7342, 3086, 539, 2489, 1798, 8960, 686, 11306, 233, 1001}},
    {"über  red  sink", {6522, 1516, 736, 14551}},
    {"THERE'S, 🛋\357\270\217, mug, small, An, and, an",
     {997, 568, 267, 11306, 233, 1392, 267, 9722, 267, 2442, 267, 550, 267, 537, 267, 550}},
    {"Laptop  MIRROR  2", {10464, 7220, 273}},
    {"', in, TOILET, Under, bedroom, basket, computer, škola, CUP",
     {5662, 530, 267, 11071, 267, 1798, 267, 8411, 267, 10338, 267, 11639, 652, 267, 35621, 74,
      3373, 267, 1937}},
    {"bedroom sink shoe desk behind spoon monitor", {8411, 14551, 7342, 6550, 2403, 14024, 10198}},
    {"under knife STOVE CAFÉ shoe in", {1798, 8960, 21423, 15304, 7342, 530}},
    {"bathtub, 1st, cup, CURTAIN, cabinet, IT'S, 椅子, 椅子, AND",
     {39942, 267, 272, 545, 267, 1937, 267, 17223, 267, 9937, 267, 585, 568, 267, 162, 97, 227,
      35751, 494, 267, 162, 97, 227, 35751, 494, 267, 537}},
    {"large clock window cabinet журнал and cup painting",
     {3638, 6716, 4879, 9937, 140, 114, 39729, 16370, 22705, 31090, 375, 537, 1937, 3086}},
    {"stove, !, spoon, ), pillow, stove", {21423, 267, 29325, 14024, 267, 2361, 12182, 267, 21423}},
    {"black of basket", {1449, 539, 10338}},
    {"couch\tplant\tFRONT\t\"\tradiator", {12724, 3912, 2184, 257, 39372}},
    {"Mug fridge TO blue ' a blanket hallway", {9722, 13491, 531, 1746, 262, 320, 12878, 26845}},
    {"🛋\357\270\217 SPOON in ' bed bottle 椅子",
     {11306, 233, 1001, 14024, 530, 262, 2722, 5392, 162, 97, 227, 35751, 494}},
    {"étagère Curtain The garage Fridge Fork", {3459, 3456, 30272, 17223, 518, 8474, 13491, 13700}},
    {"carpet &amp; 1st δωμάτιο",
     {6922, 261, 272, 545, 138, 112, 139, 231, 138, 120, 138, 105, 139, 226, 138, 117, 138, 379}},
    {"kitchen  the  ...  étagère  Clock  near  shower",
     {4485, 518, 678, 3459, 3456, 30272, 6716, 2252, 7777}},
    {"SHOE 椅子 škola Radiator window Bag with of kitchen",
     {7342, 162, 97, 227, 35751, 494, 35621, 74, 3373, 39372, 4879, 3365, 593, 539, 4485}},
    {"ARMCHAIR, keyboard, clock", {45757, 267, 13017, 267, 6716}},
    {"rug large vase - backpack plate &lt;", {19220, 3638, 20431, 268, 14894, 5135, 283}},
    {"bowl\tstove", {3814, 21423}},
    {"mirror  red  an  Wooden", {7220, 736, 550, 9057}},
    {"painting -", {3086, 268}},
    {"Carpet, Drawer, painting, Škola, there's, 椅子",
     {6922, 267, 23219, 267, 3086, 267, 35621, 74, 3373, 267, 997, 568, 267, 162, 97, 227, 35751,
      494}},
    {"armchair bathtub blue thermostat pillow", {45757, 39942, 1746, 42391, 536, 12182}},
    {"pillow  kitchen  of  spoon  plate  Café  ?", {12182, 4485, 539, 14024, 5135, 15304, 286}},
    {"office", {2171}},
    {"KEYBOARD old large book cabinet extinguisher armchair front near",
     {13017, 896, 3638, 1116, 9937, 38567, 4510, 45757, 2184, 2252}},
    {"fork\tradiator\tMetal\tpicture\tcabinet\tshelf", {13700, 39372, 4044, 1674, 9937, 10955}},
    {"or  next  next  Radiator  behind", {541, 1131, 1131, 39372, 2403}},
    {"! shower SHOWER SHOWER cup", {256, 7777, 7777, 7777, 1937}},
    {"carpet", {6922}},
    {"keyboard, near, &AMP;", {13017, 267, 2252, 267, 261}},
    {"large, pillow", {3638, 267, 12182}},
    {"2, Window, on", {273, 267, 4879, 267, 525}},
    {"behind behind white blanket Stove spoon blue In computer",
     {2403, 2403, 1579, 12878, 21423, 14024, 1746, 530, 11639, 652}},
    {"Bowl\tétagère\tGarden\tnew\tdrawer", {3814, 3459, 3456, 30272, 2756, 686, 23219}},
    {"desk\tradiator\tplant\tblue", {6550, 39372, 3912, 1746}},
    {"box", {2063}},
    {"vase", {20431}},
    {"2  ,  green  Carpet  hallway  old  pillow  carpet  shelf",
     {273, 267, 1901, 6922, 26845, 896, 12182, 6922, 10955}},
    {"curtain kitchen white FRIDGE desk 10 Metal",
     {17223, 4485, 1579, 13491, 6550, 272, 271, 4044}},
    {"of  fridge  couch  carpet  '  bottle", {539, 13491, 12724, 6922, 262, 5392}},
    {"plate Plate", {5135, 5135}},
    {"Kitchen  is  über  computer  Extinguisher  desk  café",
     {4485, 533, 6522, 1516, 11639, 652, 38567, 4510, 6550, 15304}},
    {"of of computer chair Couch knife", {539, 539, 11639, 652, 4269, 12724, 8960}},
    {"Small, THE, Book, &#9731;, chair", {2442, 267, 518, 267, 1116, 267, 38972, 267, 4269}},
    {"( spoon 10 or an towel \"", {263, 14024, 272, 271, 541, 550, 15953, 257}},
    {"cabinet of", {9937, 539}},
    {"Fork, monitor, near, large", {13700, 267, 10198, 267, 2252, 267, 3638}},
    {"on book metal 10", {525, 1116, 4044, 272, 271}},
    {"phone", {1951}},
    {"wooden  -  desk  RUG  an  in  ...", {9057, 268, 6550, 19220, 550, 530, 678}},
    {"sofa", {15723}},
    {"mouse book", {9301, 1116}},
    {"to  RADIATOR  television  (", {531, 39372, 8608, 263}},
    {"living\tbathroom\t椅子", {2815, 8470, 162, 97, 227, 35751, 494}},
    {"it's, garden, ?, there's, television, !, 10, shoe, BEDROOM",
     {585, 568, 267, 2756, 267, 41628, 997, 568, 267, 8608, 267, 29325, 272, 271, 267, 7342, 267,
      8411}},
    {"3.5\tCLOCK\tCarpet\tit's\tcouch\tred\tgarage\tgreen",
     {274, 269, 276, 6716, 6922, 585, 568, 12724, 736, 8474, 1901}},
    {"box", {2063}},
    {"sofa ... blanket 3.5 room small bedroom",
     {15723, 678, 12878, 274, 269, 276, 1530, 2442, 8411}},
    {"desk or plant &lt; painting Mirror .", {6550, 541, 3912, 283, 3086, 7220, 269}},
    {"keyboard a toilet behind BATHROOM keyboard new SHOE thermostat",
     {13017, 320, 11071, 2403, 8470, 13017, 686, 7342, 42391, 536}},
    {"white, it's, AN, &amp;, phone, extinguisher",
     {1579, 267, 585, 568, 267, 550, 267, 5, 267, 1951, 267, 38567, 4510}},
    {"clock near cabinet", {6716, 2252, 9937}},
    {"42nd, radiator, BLANKET", {275, 273, 1764, 267, 39372, 267, 12878}},
    {",", {267}},
    {"an  bed  2", {550, 2722, 273}},
    {"?\tbackpack\tškola\tcouch\tliving\t椅子\twooden\tpillow\tSofa",
     {286, 14894, 35621, 74, 3373, 12724, 2815, 162, 97, 227, 35751, 494, 9057, 12182, 15723}},
    {"office", {2171}},
    {"1st Small oven Door", {272, 545, 2442, 12579, 2489}},
    {"table\tSMALL\ttelevision\t1st\t10\tFront", {2175, 2442, 8608, 272, 545, 272, 271, 2184}},
    {"Thermostat window desk VASE of δωμάτιο painting Monitor škola",
     {42391, 536, 4879, 6550, 20431, 539, 138, 112, 139, 231, 138, 120, 138, 105, 139, 226, 138,
      117, 138, 379, 3086, 10198, 35621, 74, 3373}},
    {"extinguisher keyboard book table Large", {38567, 4510, 13017, 1116, 2175, 3638}},
    {"picture\tshoe\ttv\t-\t?", {1674, 7342, 1583, 268, 286}},
    {") window &#9731;", {264, 4879, 1741, 481}},
    {"журнал  mouse  pillow  &amp;  -  pillow  couch",
     {140, 114, 39729, 16370, 22705, 31090, 375, 9301, 12182, 261, 268, 12182, 12724}},
    {"front, knife, Sink, Table", {2184, 267, 8960, 267, 14551, 267, 2175}},
    {"computer, cabinet", {11639, 652, 267, 9937}},
    {"cabinet WOODEN über black bed ...", {9937, 9057, 6522, 1516, 1449, 2722, 678}},
    {"MUG  the  bedroom  the  plant  garden", {9722, 518, 8411, 518, 3912, 2756}},
    {"Carpet Bag backpack SHOE with hallway armchair toilet",
     {6922, 3365, 14894, 7342, 593, 26845, 45757, 11071}},
    {"window, oven, &#9731;, &lt;, fridge, window",
     {4879, 267, 12579, 267, 38972, 267, 27, 267, 13491, 267, 4879}},
    {"\"\tpillow\tdrawer", {257, 12182, 23219}},
    {"stove or desk 3.5 clock BED door", {21423, 541, 6550, 274, 269, 276, 6716, 2722, 2489}},
    {"green Chair mouse étagère", {1901, 4269, 9301, 3459, 3456, 30272}},
    {"OF in \" there's television black Curtain white",
     {539, 530, 257, 997, 568, 8608, 1449, 17223, 1579}},
    {"Office Computer ( TV Window", {2171, 11639, 652, 263, 1583, 4879}},
    {"!", {256}},
    {"it's", {585, 568}},
    {"\"\tthere's\t.\tchair\ttowel\tstove\t42nd\trug\tcarpet",
     {257, 997, 568, 269, 4269, 15953, 21423, 275, 273, 1764, 19220, 6922}},
    {"1st of and the stove WITH Door garden", {272, 545, 539, 537, 518, 21423, 593, 2489, 2756}},
    {"sink old 2 3.5 bowl stove box with",
     {14551, 896, 273, 274, 269, 276, 3814, 21423, 2063, 593}},
    {"is garden", {533, 2756}},
    {"new, !", {686, 267, 256}},
    {"Or an Garden bowl", {541, 550, 2756, 3814}},
    {"cabinet  near  Sofa  1st  living  kitchen  škola",
     {9937, 2252, 15723, 272, 545, 2815, 4485, 35621, 74, 3373}},
    {"white ! NEW shoe is bedroom", {1579, 256, 686, 7342, 533, 8411}},
    {"bathtub, 椅子, green, EXTINGUISHER, shower, cabinet",
     {39942, 267, 162, 97, 227, 35751, 494, 267, 1901, 267, 38567, 4510, 267, 7777, 267, 9937}},
    {"lamp green plate WITH THE škola window is an",
     {10725, 1901, 5135, 593, 518, 35621, 74, 3373, 4879, 533, 550}},
    {"Box\tof\tsink", {2063, 539, 14551}},
    {"BOWL door )", {3814, 2489, 264}},
    {"!  2  OFFICE  STOVE  pillow  carpet  !  window",
     {256, 273, 2171, 21423, 12182, 6922, 256, 4879}},
    {"STOVE\tin", {21423, 530}},
    {"\" there's AND to carpet &lt; bathroom and", {257, 997, 568, 537, 531, 6922, 283, 8470, 537}},
    {"bed\tGARDEN", {2722, 2756}},
    {"it's A phone it's there's Old sink carpet shoe",
     {585, 568, 320, 1951, 585, 568, 997, 568, 896, 14551, 6922, 7342}},
    {"Tv pillow of to RADIATOR to window blanket shower",
     {1583, 12182, 539, 531, 39372, 531, 4879, 12878, 7777}},
    {"cup There's", {1937, 997, 568}},
    {"..., (, an, toilet, phone", {42717, 7, 267, 550, 267, 11071, 267, 1951}},
    {"SHOE carpet black", {7342, 6922, 1449}},
    {") 2 picture picture Keyboard drawer", {264, 273, 1674, 1674, 13017, 23219}},
    {"sink of carpet cup large ) knife", {14551, 539, 6922, 1937, 3638, 264, 8960}},
    {"MONITOR bedroom Bowl shower front bathroom", {10198, 8411, 3814, 7777, 2184, 8470}},
    {"knife keyboard sofa", {8960, 13017, 15723}},
    {"42nd CARPET , picture mirror near is", {275, 273, 1764, 6922, 267, 1674, 7220, 2252, 533}},
    {"cabinet  bathroom  front  '  fork  Green  old", {9937, 8470, 2184, 262, 13700, 1901, 896}},
    {"bed knife small", {2722, 8960, 2442}},
};
// clang-format on

// ---- (b) byte -> unicode -----------------------------------------------------------------

TEST(ByteToUnicode, PrintableBytesAreThemselvesAndThe68OthersFollowU0100) {
  const auto& t = byte_to_unicode();
  char32_t next = 0x100;
  int remapped = 0;
  for (int b = 0; b < 256; ++b) {
    const bool printable = (b >= 33 && b <= 126) || (b >= 161 && b <= 172) || b >= 174;
    if (printable) {
      EXPECT_EQ(t[static_cast<size_t>(b)], static_cast<char32_t>(b)) << b;
    } else {
      EXPECT_EQ(t[static_cast<size_t>(b)], next++) << b;
      ++remapped;
    }
  }
  EXPECT_EQ(remapped, 68);
  EXPECT_EQ(t[0], 0x100u);
  EXPECT_EQ(t[' '], 0x120u);  // the familiar 'Ġ'
  EXPECT_EQ(t[127], 0x121u);
  EXPECT_EQ(t[160], 0x142u);
  EXPECT_EQ(t[173], 0x143u);                                       // soft hyphen, the last one
  EXPECT_EQ(std::set<char32_t>(t.begin(), t.end()).size(), 256u);  // a bijection
}

TEST(ByteToUnicode, VocabularyIdsFollowTheTableOrder) {
  const BpeTokenizer t = synthetic();
  // 0-187 printable bytes in increasing order, 188-255 the remapped ones, +256 with </w>.
  EXPECT_EQ(decode_ok(t, {0}), "!");
  EXPECT_EQ(decode_ok(t, {64}), "a");
  EXPECT_EQ(decode_ok(t, {93}), "~");
  EXPECT_EQ(decode_ok(t, {188, 188 + 32}), std::string("\0 ", 2));  // bytes 0 and space
  EXPECT_EQ(decode_ok(t, {320}), "a ");
  EXPECT_EQ(encode_ok(t, "~"), Ids{93 + 256});
  EXPECT_EQ(encode_ok(t, std::string("\x7f", 1)), Ids{188 + 33 + 256});  // byte 127
}

// ---- (a) BPE algorithm on the synthetic merges ------------------------------------------

TEST(SyntheticBpe, VocabularyLayout) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(t.num_merges(), 15u);
  EXPECT_EQ(t.vocab_size(), 512u + 15u + 2u);
  EXPECT_EQ(t.sot_id(), 527);
  EXPECT_EQ(t.eot_id(), 528);
  EXPECT_EQ(t.origin(), "synthetic");
  EXPECT_EQ(decode_ok(t, {512, 513, 519, 527, 528}), "ababc hello <|startoftext|><|endoftext|>");
}

TEST(SyntheticBpe, HandWorkedWords) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(encode_ok(t, "abc"), (Ids{513}));              // a b c</w> -> ab c</w> -> abc</w>
  EXPECT_EQ(encode_ok(t, "hello"), (Ids{519}));            // he, ll, hell, hello</w>
  EXPECT_EQ(encode_ok(t, "hellx"), (Ids{518, 87 + 256}));  // hell x</w>
  EXPECT_EQ(encode_ok(t, "e"), (Ids{68 + 256}));           // one symbol: e</w>
  EXPECT_EQ(encode_ok(t, "a b c"), (Ids{320, 321, 322}));
  EXPECT_EQ(encode_ok(t, "cccd"), (Ids{515, 67 + 256}));  // cc c d</w> -> ccc d</w>
  EXPECT_EQ(encode_ok(t, ""), Ids{});
}

TEST(SyntheticBpe, EndOfWordMarkerIsPartOfTheSymbol) {
  const BpeTokenizer t = synthetic();
  // "a b" merges a with b, not with b</w>.
  EXPECT_EQ(encode_ok(t, "abab"), (Ids{512, 64, 65 + 256}));
  // "xyz" ends in z</w>, which no merge with xy covers.
  EXPECT_EQ(encode_ok(t, "xyz"), (Ids{523, 89 + 256}));
}

TEST(SyntheticBpe, LowestRankWinsOverLeftmost) {
  const BpeTokenizer t = synthetic();
  // b c c d</w>: "b c" (rank 9) is leftmost, "c c" (rank 2) is lower: b cc d</w>.
  EXPECT_EQ(encode_ok(t, "bccd"), (Ids{65, 514, 67 + 256}));
}

TEST(SyntheticBpe, AllNonOverlappingOccurrencesLeftToRight) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(encode_ok(t, "ccccc"), (Ids{514, 514, 66 + 256}));  // cc cc c</w>
  EXPECT_EQ(encode_ok(t, "aaaa"), (Ids{520, 64, 320}));         // aa a a</w>, not a aa a</w>
}

TEST(SyntheticBpe, DuplicateStringsTakeTheLaterIdAndMergeAsOneSymbol) {
  const BpeTokenizer t = synthetic();
  // x y z z</w>: "y z" (10) then "x yz" (12) gives "xyz", whose id is 525 (rank 13's).
  EXPECT_EQ(encode_ok(t, "xyzz"), (Ids{525, 89 + 256}));
  // ... and that symbol takes part in "xyz q</w>" (14) whichever merge formed it.
  EXPECT_EQ(encode_ok(t, "xyzq"), (Ids{526}));
  EXPECT_EQ(decode_ok(t, {524}), "xyz");
  EXPECT_EQ(decode_ok(t, {525}), "xyz");
}

TEST(SyntheticBpe, SpecialTokensInTheText) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(encode_ok(t, "<|endoftext|>"), (Ids{528}));
  EXPECT_EQ(encode_ok(t, "a<|startoftext|>"), (Ids{320, 527}));
  EXPECT_EQ(encode_ok(t, "<|ENDOFTEXT|>"), (Ids{528}));  // lowercased first
  // Part of a punctuation run, the literal is not special: "!<|" then letters.
  const Ids ids = encode_ok(t, "!<|endoftext|>");
  EXPECT_EQ(std::count(ids.begin(), ids.end(), 528), 0);
}

TEST(SyntheticBpe, NonAsciiBytesUseTheirByteSymbols) {
  const BpeTokenizer t = synthetic();
  // U+00E9 is C3 A9: byte 0xC3 -> id 106 + (0xC3 - 174), byte 0xA9 -> 94 + (0xA9 - 161) + 256.
  EXPECT_EQ(encode_ok(t, "\xc3\xa9"), (Ids{127, 358}));
  EXPECT_EQ(decode_ok(t, {127, 358}), "\xc3\xa9 ");
}

// Random merges over a small alphabet (duplicate strings and duplicate pairs included)
// against the string-based oracle.
TEST(SyntheticBpe, RandomMergesMatchTheOracle) {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    std::mt19937 rng(seed);
    // Letters of the random words; odd seeds include a 2-byte letter.
    const std::vector<std::string> letters = seed % 2
                                                 ? std::vector<std::string>{"a", "b", "\xc3\xa9"}
                                                 : std::vector<std::string>{"a", "b", "c", "d"};
    // Merge symbols as the file spells them: the byte symbols of the letters' bytes.
    std::vector<std::string> symbols;
    for (const auto& l : letters) {
      for (const char c : l)
        symbols.push_back(utf8(byte_to_unicode()[static_cast<unsigned char>(c)]));
    }
    std::string text = "#version: random " + std::to_string(seed) + "\n";
    const int n_merges = 40 + static_cast<int>(seed) * 10;
    for (int i = 0; i < n_merges; ++i) {
      const std::string a = symbols[rng() % symbols.size()];
      std::string b = symbols[rng() % symbols.size()];
      if (rng() % 3 == 0) b += "</w>";
      text += a + " " + b + "\n";
      if (b.size() < 4 || b.substr(b.size() - 4) != "</w>") symbols.push_back(a + b);
    }
    auto t = BpeTokenizer::from_merges_text(text, "random");
    ASSERT_TRUE(t.ok()) << t.error().message;
    const OracleBpe oracle(text);
    ASSERT_EQ(t->vocab_size(), oracle.vocab_size());
    for (int w = 0; w < 300; ++w) {
      std::string word;
      const size_t len = 1 + rng() % 14;
      for (size_t k = 0; k < len; ++k) word += letters[rng() % letters.size()];
      ASSERT_EQ(encode_ok(*t, word), oracle.encode_word(word)) << "seed " << seed << " " << word;
    }
  }
}

TEST(SyntheticBpe, LoadsPlainGzipAndCrlfFiles) {
  TempDir dir;
  const std::string plain = dir.file("merges.txt"), gz = dir.file("merges.txt.gz"),
                    crlf = dir.file("crlf.txt");
  write_file(plain, kSyntheticMerges);
  write_gz(gz, kSyntheticMerges);
  std::string with_cr;
  for (const char c : kSyntheticMerges)
    with_cr += c == '\n' ? std::string("\r\n") : std::string(1, c);
  write_file(crlf, with_cr);
  const BpeTokenizer reference = synthetic();
  for (const auto& path : {plain, gz, crlf}) {
    auto t = BpeTokenizer::load(path);
    ASSERT_TRUE(t.ok()) << path << ": " << t.error().message;
    EXPECT_EQ(t->origin(), path);
    EXPECT_EQ(t->vocab_size(), reference.vocab_size());
    for (const char* w : {"hello abc", "xyzq bccd", "aaaa ccccc"}) {
      EXPECT_EQ(encode_ok(*t, w), encode_ok(reference, w)) << path;
    }
  }
  // Without the final newline, the last merge still counts.
  std::string no_newline(kSyntheticMerges);
  no_newline.pop_back();
  auto t = BpeTokenizer::from_merges_text(no_newline, "x");
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->num_merges(), 15u);
}

TEST(SyntheticBpe, AtMost48894MergesAreRead) {
  std::string text = "#header\n";
  for (size_t i = 0; i < BpeTokenizer::kMaxMerges; ++i) text += "a b\n";
  text += "this line is beyond the limit and never parsed\n";
  auto t = BpeTokenizer::from_merges_text(text, "big");
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->num_merges(), BpeTokenizer::kMaxMerges);
  EXPECT_EQ(t->sot_id(), 49406);
  EXPECT_EQ(t->eot_id(), 49407);
  EXPECT_EQ(t->vocab_size(), 49408u);
}

// ---- (c) regex split ----------------------------------------------------------------------

using Words = std::vector<std::string>;

TEST(Split, Contractions) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(split_ok(t, "it's"), (Words{"it", "'s"}));
  EXPECT_EQ(split_ok(t, "don't stop"), (Words{"don", "'t", "stop"}));
  EXPECT_EQ(split_ok(t, "we're they've i'm you'll he'd"),
            (Words{"we", "'re", "they", "'ve", "i", "'m", "you", "'ll", "he", "'d"}));
  EXPECT_EQ(split_ok(t, "'tis"), (Words{"'t", "is"}));  // the contraction wins the alternation
  EXPECT_EQ(split_ok(t, "it''s"), (Words{"it", "''", "s"}));
  EXPECT_EQ(split_ok(t, "IT'S"), (Words{"IT", "'S"}));  // caseless
  EXPECT_EQ(split_ok(t, "rock'n'roll"), (Words{"rock", "'", "n", "'", "roll"}));
}

TEST(Split, NumbersAreSplitPerDigit) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(split_ok(t, "2024"), (Words{"2", "0", "2", "4"}));
  EXPECT_EQ(split_ok(t, "room101"), (Words{"room", "1", "0", "1"}));
  EXPECT_EQ(split_ok(t, "1.5"), (Words{"1", ".", "5"}));
  EXPECT_EQ(split_ok(t, "\xc2\xbd\xe2\x91\xa0"), (Words{"\xc2\xbd", "\xe2\x91\xa0"}));  // No
  EXPECT_EQ(split_ok(t, "\xd9\xa3x"), (Words{"\xd9\xa3", "x"}));  // ARABIC-INDIC DIGIT THREE
}

TEST(Split, PunctuationRuns) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(split_ok(t, "hello,world!!!"), (Words{"hello", ",", "world", "!!!"}));
  EXPECT_EQ(split_ok(t, "...?! (red)"), (Words{"...?!", "(", "red", ")"}));
  EXPECT_EQ(split_ok(t, "c++ a-b a_b"), (Words{"c", "++", "a", "-", "b", "a", "_", "b"}));
  // Emoji (So) are "other" characters too.
  EXPECT_EQ(split_ok(t,
                     "a\xf0\x9f\x98\x80\xf0\x9f\x98\x80"
                     "b"),
            (Words{"a", "\xf0\x9f\x98\x80\xf0\x9f\x98\x80", "b"}));
  EXPECT_EQ(split_ok(t, "!<|endoftext|>"), (Words{"!<|", "endoftext", "|>"}));
  EXPECT_EQ(split_ok(t, "<|startoftext|>hi<|endoftext|>"),
            (Words{"<|startoftext|>", "hi", "<|endoftext|>"}));
}

TEST(Split, UnicodeLettersAndWhitespace) {
  const BpeTokenizer t = synthetic();
  EXPECT_EQ(split_ok(t, "caf\xc3\xa9 na\xc3\xafve"), (Words{"caf\xc3\xa9", "na\xc3\xafve"}));
  // Han, Katakana and the prolonged sound mark (Lm) are all \p{L}.
  EXPECT_EQ(split_ok(t, "\xe6\x9d\xb1\xe4\xba\xac\xe3\x82\xbf\xe3\x83\xaf\xe3\x83\xbc"),
            (Words{"\xe6\x9d\xb1\xe4\xba\xac\xe3\x82\xbf\xe3\x83\xaf\xe3\x83\xbc"}));
  EXPECT_EQ(split_ok(t, "\xd0\xbc\xd0\xbe\xd1\x81\xd0\xba\xd0\xb2\xd0\xb0 \xce\xb1\xce\xb8"),
            (Words{"\xd0\xbc\xd0\xbe\xd1\x81\xd0\xba\xd0\xb2\xd0\xb0", "\xce\xb1\xce\xb8"}));
  // A combining mark (Mn) is not \p{L}: decomposed input splits (the NFC limitation).
  EXPECT_EQ(split_ok(t, "e\xcc\x81"), (Words{"e", "\xcc\x81"}));
  EXPECT_EQ(split_ok(t,
                     " a \t b\xe3\x80\x80"
                     "c "),
            (Words{"a", "b", "c"}));  // U+3000 is \s
  EXPECT_EQ(split_ok(t, ""), Words{});
}

// ---- (d) cleaning -------------------------------------------------------------------------

TEST(Clean, HtmlEntitiesUnescapedTwice) {
  EXPECT_EQ(clean_ok("&amp;"), "&");
  EXPECT_EQ(clean_ok("&amp;amp;"), "&");
  EXPECT_EQ(clean_ok("&amp;amp;amp;"), "&amp;");  // only twice
  EXPECT_EQ(clean_ok("&lt;b&gt;"), "<b>");
  EXPECT_EQ(clean_ok("&quot;x&quot; &#39;y&apos;"), "\"x\" 'y'");
  EXPECT_EQ(clean_ok("&AMP;&LT;&GT;&QUOT;"), "&<>\"");
  EXPECT_EQ(clean_ok("a&nbsp;b &nbsp;"), "a b");  // U+00A0 is whitespace
  EXPECT_EQ(clean_ok("AT&T &; &#; &x"), "at&t &; &#; &x");
}

TEST(Clean, HtmlLegacyEntitiesWithoutSemicolon) {  // as Python's html.unescape
  EXPECT_EQ(clean_ok("&lt"), "<");
  EXPECT_EQ(clean_ok("&ltb"), "<b");
  EXPECT_EQ(clean_ok("&amplifier"), "&lifier");
  EXPECT_EQ(clean_ok("a&nbspb"), "a b");
  EXPECT_EQ(clean_ok("&apos"), "&apos");        // apos is not a legacy entity
  EXPECT_EQ(clean_ok("&eacute;"), "&eacute;");  // unsupported named entity: kept (documented)
}

TEST(Clean, HtmlNumericReferences) {  // expected values from Python's html.unescape
  EXPECT_EQ(clean_ok("&#65;&#x42;&#X43"), "abc");
  EXPECT_EQ(clean_ok("&#x1F600;"), "\xf0\x9f\x98\x80");
  EXPECT_EQ(clean_ok("&#128;5"),
            "\xe2\x82\xac"
            "5");                             // cp1252 for 0x80-0x9F
  EXPECT_EQ(clean_ok("&#x9F;"), "\xc3\xbf");  // U+0178, lowercased to U+00FF
  EXPECT_EQ(clean_ok("&#129;"), "\xc2\x81");  // undefined in cp1252: itself
  EXPECT_EQ(clean_ok("&#0;"), "\xef\xbf\xbd");
  EXPECT_EQ(clean_ok("&#xD800;"), "\xef\xbf\xbd");
  EXPECT_EQ(clean_ok("&#x110000;"), "\xef\xbf\xbd");
  EXPECT_EQ(clean_ok("&#99999999999999999999;"), "\xef\xbf\xbd");
  EXPECT_EQ(clean_ok("&#1;x&#xfffe;y&#x7f;"), "xy");  // invalid code points vanish
  EXPECT_EQ(clean_ok("&#13;x"), "x");                 // \r, then stripped
  EXPECT_EQ(clean_ok("&amp;#65;"), "a");              // the second pass
}

TEST(Clean, Whitespace) {
  EXPECT_EQ(clean_ok("  a \t\n b  "), "a b");
  EXPECT_EQ(clean_ok("\xe3\x80\x80"
                     "a\xc2\xa0\xe2\x80\x83"
                     "b\xe2\x80\xa8"),
            "a b");
  EXPECT_EQ(clean_ok("\x1c\x1dz\x1e\x1f"), "z");  // Python's isspace includes U+001C-001F
  EXPECT_EQ(clean_ok("a\xe2\x80\x8b"
                     "b"),
            "a\xe2\x80\x8b"
            "b");  // U+200B is not whitespace
  EXPECT_EQ(clean_ok(""), "");
  EXPECT_EQ(clean_ok(" \n "), "");
}

TEST(Clean, Lowercase) {
  EXPECT_EQ(clean_ok("A PHOTO Of"), "a photo of");
  EXPECT_EQ(clean_ok("\xc3\x80\xc3\x89\xc3\x8e"), "\xc3\xa0\xc3\xa9\xc3\xae");  // ÀÉÎ
  EXPECT_EQ(clean_ok("\xce\x91\xce\x98\xce\x97"), "\xce\xb1\xce\xb8\xce\xb7");  // ΑΘΗ
  EXPECT_EQ(clean_ok("\xd0\x9c\xd0\x9e"), "\xd0\xbc\xd0\xbe");                  // МО
  EXPECT_EQ(clean_ok("\xc4\xb0"), "i\xcc\x87");         // U+0130 -> i + U+0307, as Python
  EXPECT_EQ(clean_ok("\xc7\x85"), "\xc7\x86");          // titlecase U+01C5 -> U+01C6
  EXPECT_EQ(clean_ok("\xe2\x85\xab"), "\xe2\x85\xbb");  // Roman numeral U+216B -> U+217B
  // Documented divergence: Python gives the final sigma U+03C2 here.
  EXPECT_EQ(clean_ok("\xce\x9f\xce\xa3"), "\xce\xbf\xcf\x83");
}

TEST(Clean, FtfySubset) {
  EXPECT_EQ(clean_ok("kid\xe2\x80\x99s"), "kid's");
  EXPECT_EQ(clean_ok("\xe2\x80\x9cx\xe2\x80\x9d \xca\xbc"), "\"x\" '");
  EXPECT_EQ(clean_ok("\xef\xbc\xa1\xef\xbd\x82\xef\xbd\x83\xef\xbc\x81"), "abc!");  // fullwidth
}

// Every code point's lowercase against glibc's C.UTF-8 towlower (the same Unicode 14 simple
// mappings; U+0130 is the one full mapping, tested above).
TEST(Clean, LowercaseMatchesGlibcForEveryCodePoint) {
  locale_t loc = newlocale(LC_CTYPE_MASK, "C.UTF-8", static_cast<locale_t>(nullptr));
  if (loc == static_cast<locale_t>(nullptr)) GTEST_SKIP() << "no C.UTF-8 locale";
  int checked = 0, mismatches = 0;
  for (char32_t c = 1; c < 0x110000; ++c) {
    if ((c >= 0xD800 && c <= 0xDFFF) || c == 0x130 || c == '&' || c == 0x2BC ||
        (c >= 0x2018 && c <= 0x201F) || (c >= 0xFF01 && c <= 0xFF5E)) {
      continue;
    }
    const auto r = clean_text(utf8(c));
    ASSERT_TRUE(r.ok());
    if (r->empty()) continue;  // whitespace
    const auto lower = static_cast<char32_t>(towlower_l(static_cast<wint_t>(c), loc));
    if (*r != utf8(lower) && ++mismatches <= 10) {
      ADD_FAILURE() << std::hex << "U+" << static_cast<uint32_t>(c);
    }
    ++checked;
  }
  freelocale(loc);
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(checked, 1'000'000);
}

// ---- (f) errors ---------------------------------------------------------------------------

void expect_error(const common::Result<BpeTokenizer>& r, std::string_view needle) {
  ASSERT_FALSE(r.ok()) << "expected an error containing '" << needle << "'";
  EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
}

TEST(Errors, MissingFile) {
  expect_error(BpeTokenizer::load("/nonexistent/bpe_simple_vocab_16e6.txt.gz"),
               "'/nonexistent/bpe_simple_vocab_16e6.txt.gz': cannot open: No such file");
}

TEST(Errors, TruncatedAndCorruptGzip) {
  TempDir dir;
  std::string big = "#version: 0.2\n";
  for (int i = 0; i < 3000; ++i) big += "a b\nab c</w>\n";
  const std::string gz = dir.file("m.gz");
  write_gz(gz, big);
  const std::string bytes = read_file(gz);
  ASSERT_GT(bytes.size(), 40u);
  write_file(dir.file("truncated.gz"), bytes.substr(0, bytes.size() - 10));
  expect_error(BpeTokenizer::load(dir.file("truncated.gz")), "truncated.gz");
  write_file(dir.file("header_only.gz"), bytes.substr(0, 12));
  expect_error(BpeTokenizer::load(dir.file("header_only.gz")), "header_only.gz");
  std::string corrupt = bytes;
  for (size_t i = 12; i < corrupt.size() - 8; i += 3) corrupt[i] = static_cast<char>(~corrupt[i]);
  write_file(dir.file("corrupt.gz"), corrupt);
  expect_error(BpeTokenizer::load(dir.file("corrupt.gz")), "corrupt.gz");
  std::string bad_crc = bytes;
  bad_crc[bad_crc.size() - 6] = static_cast<char>(~bad_crc[bad_crc.size() - 6]);
  write_file(dir.file("crc.gz"), bad_crc);
  expect_error(BpeTokenizer::load(dir.file("crc.gz")), "crc.gz");
  ASSERT_TRUE(BpeTokenizer::load(gz).ok());
  expect_error(BpeTokenizer::load(dir.file("")), "");  // a directory
}

TEST(Errors, MalformedMergeLines) {
  const auto parse = [](std::string_view body) {
    return BpeTokenizer::from_merges_text("#header\na b\n" + std::string(body), "bad");
  };
  expect_error(parse("ab\n"), "merge 1 (line 3): expected two symbols separated by one space");
  expect_error(parse("a  b\n"), "merge 1 (line 3)");
  expect_error(parse(" a b\n"), "merge 1 (line 3)");
  expect_error(parse("a b c\n"), "merge 1 (line 3)");
  expect_error(parse("a \n"), "merge 1 (line 3)");
  expect_error(parse("\nc d\n"), "merge 1 (line 3)");  // an empty line before the end
  expect_error(parse("a\tb c\n"), "U+0009 is not a byte symbol");
  expect_error(parse("a \xc5\x84\n"), "U+0144 is not a byte symbol");  // past U+0143
  expect_error(parse("\xc2\xad b\n"), "U+00AD is not a byte symbol");  // byte 173 is remapped
  ASSERT_TRUE(parse("a \xc3\xa9\n").ok());  // U+00E9 is the symbol of byte 0xE9
  expect_error(BpeTokenizer::from_merges_text("", "empty"), "'empty': empty");
  expect_error(BpeTokenizer::from_merges_text("#header only\n", "h"), "no merge lines");
  expect_error(BpeTokenizer::from_merges_text("#header\na b\n\xff\n", "u"),
               "'u' is not valid UTF-8 (byte 12 of 14)");
}

TEST(Errors, InvalidUtf8Text) {
  const BpeTokenizer t = synthetic();
  for (const std::string& bad : {std::string("abc\xff"), std::string("\xc3"),
                                 std::string("\xc0\xaf"),          // overlong
                                 std::string("\xed\xa0\x80"),      // surrogate
                                 std::string("\xf4\x90\x80\x80"),  // > U+10FFFF
                                 std::string("a\x80")}) {
    const auto e = t.encode(bad);
    ASSERT_FALSE(e.ok());
    EXPECT_NE(e.error().message.find("not valid UTF-8 (byte "), std::string::npos)
        << e.error().message;
    EXPECT_FALSE(t.tokenize(bad).ok());
    EXPECT_FALSE(t.split(bad).ok());
    EXPECT_FALSE(clean_text(bad).ok());
  }
  EXPECT_EQ(t.encode("abc\xff").error().message,
            "clip tokenizer: the text is not valid UTF-8 (byte 3 of 4)");
}

TEST(Errors, TooLongTextAndTruncation) {
  const BpeTokenizer t = synthetic();
  std::string text;
  for (int i = 0; i < 80; ++i) text += "e ";  // 80 tokens of id 324
  const auto err = t.tokenize(text);
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.error().message.find("the text has 80 BPE tokens, at most 75 fit the 77-token"),
            std::string::npos)
      << err.error().message;
  EXPECT_FALSE(t.tokenize(text, TruncateMode::kError).ok());
  const auto cut = t.tokenize(text, TruncateMode::kTruncate);
  ASSERT_TRUE(cut.ok());
  EXPECT_EQ((*cut)[0], 527);
  for (size_t i = 1; i <= 75; ++i) EXPECT_EQ((*cut)[i], 324) << i;
  EXPECT_EQ((*cut)[76], 528);
  // Exactly 75 fits either way, with no padding left.
  std::string fits;
  for (int i = 0; i < 75; ++i) fits += "e ";
  const auto full = t.tokenize(fits);
  ASSERT_TRUE(full.ok());
  EXPECT_EQ((*full)[76], 528);
  EXPECT_EQ(*full, *t.tokenize(fits, TruncateMode::kTruncate));
  // Short text: zero padding after <|endoftext|>.
  EXPECT_EQ(*t.tokenize("abc"), padded({527, 513, 528}));
  EXPECT_EQ(*t.tokenize(""), padded({527, 528}));
}

TEST(Errors, DecodeIdOutsideTheVocabulary) {
  const BpeTokenizer t = synthetic();
  const auto r = t.decode(Ids{1, 529});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "clip tokenizer: id 529 at position 1 is outside the vocabulary [0, 529)");
  EXPECT_FALSE(t.decode(Ids{-1}).ok());
}

// ---- (g) decode ---------------------------------------------------------------------------

TEST(Decode, RoundTripGivesTheCleanedWords) {
  const BpeTokenizer t = synthetic();
  for (const char* s : {"hello abc", "  A  Red\tSOFA  ", "it's 2024!!! (ok)", "&lt;x&gt;",
                        "caf\xc3\xa9 \xe6\x9d\xb1\xe4\xba\xac \xf0\x9f\x98\x80"}) {
    EXPECT_EQ(decode_ok(t, encode_ok(t, s)), words_with_spaces(t, s)) << s;
  }
  // Space-separated lowercase ASCII words come back as the cleaned text plus a space.
  EXPECT_EQ(decode_ok(t, encode_ok(t, "  A  Red\tSOFA  ")), "a red sofa ");
}

TEST(Decode, InvalidUtf8BecomesReplacementCharacters) {
  const BpeTokenizer t = synthetic();
  // Byte 0xC3 (id 127) alone, then "a": one U+FFFD, as Python's errors="replace".
  EXPECT_EQ(decode_ok(t, {127, 64}),
            "\xef\xbf\xbd"
            "a");
  // E2 82 (a truncated 3-byte sequence) is one maximal subpart: one U+FFFD.
  const int32_t e2 = 106 + (0xE2 - 174), x82 = 188 + 33 + (0x82 - 127);
  EXPECT_EQ(decode_ok(t, {e2, x82, 64}),
            "\xef\xbf\xbd"
            "a");
  EXPECT_EQ(decode_ok(t, {x82, x82}), "\xef\xbf\xbd\xef\xbf\xbd");
  EXPECT_EQ(decode_ok(t, {}), "");
}

// ---- concurrency --------------------------------------------------------------------------

void expect_concurrent_encodes_agree(const BpeTokenizer& t, const std::vector<std::string>& texts) {
  std::vector<Ids> expected;
  for (const auto& s : texts) expected.push_back(encode_ok(t, s));
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (int round = 0; round < 20; ++round) {
        for (size_t i = 0; i < texts.size(); ++i) {
          const size_t j = (i + static_cast<size_t>(k) * 7) % texts.size();
          const auto r = t.encode(texts[j]);
          if (!r.ok() || *r != expected[j]) ++mismatches;
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(Concurrency, ConstMethodsFromSeveralThreads) {
  expect_concurrent_encodes_agree(synthetic(), {"hello abc", "xyzq bccd", "it's 2024", "aaaa"});
}

// ---- (e) the real vocabulary ---------------------------------------------------------------

TEST(RealVocab, PhotoOfACat) {
  SKIP_WITHOUT_REAL_VOCAB();
  const BpeTokenizer& t = real();
  EXPECT_EQ(t.vocab_size(), 49408u);
  EXPECT_EQ(t.num_merges(), 48894u);
  EXPECT_EQ(t.sot_id(), 49406);
  EXPECT_EQ(t.eot_id(), 49407);
  const auto ids = t.tokenize("a photo of a cat");
  ASSERT_TRUE(ids.ok()) << ids.error().message;
  EXPECT_EQ(*ids, padded({49406, 320, 1125, 539, 320, 2368, 49407}));
  EXPECT_EQ(*t.tokenize("A Photo of a CAT."),
            padded({49406, 320, 1125, 539, 320, 2368, 269, 49407}));
}

TEST(RealVocab, GoldenTable) {
  SKIP_WITHOUT_REAL_VOCAB();
  const BpeTokenizer& t = real();
  size_t n = 0;
  for (const Golden& g : kGoldens) {
    EXPECT_EQ(encode_ok(t, g.text), g.ids) << "'" << g.text << "'";
    const auto ctx = t.tokenize(g.text);
    ASSERT_TRUE(ctx.ok()) << g.text;
    ContextTokens want{};
    want[0] = 49406;
    std::copy(g.ids.begin(), g.ids.end(), want.begin() + 1);
    want[g.ids.size() + 1] = 49407;
    EXPECT_EQ(*ctx, want) << g.text;
    ++n;
  }
  EXPECT_EQ(n, 334u);
}

TEST(RealVocab, RandomWordsMatchTheOracle) {
  SKIP_WITHOUT_REAL_VOCAB();
  const BpeTokenizer& t = real();
  const OracleBpe oracle(read_gz(kRealVocab));
  ASSERT_EQ(oracle.vocab_size(), 49408u);
  // Lowercase letters only (ASCII and a few non-ASCII lowercase letters), so that every word
  // is one regex match and cleaning leaves it alone.
  const std::vector<std::string> letters = {
      "a",        "b",        "c",        "d",        "e",        "f",           "g",
      "h",        "i",        "j",        "k",        "l",        "m",           "n",
      "o",        "p",        "q",        "r",        "s",        "t",           "u",
      "v",        "w",        "x",        "y",        "z",        "e",           "a",
      "o",        "i",        "n",        "r",        "s",        "t",           "\xc3\xa9",
      "\xc3\xbc", "\xc3\xb1", "\xc3\x9f", "\xce\xb1", "\xd0\xb6", "\xe6\x9d\xb1"};
  std::mt19937 rng(7);
  for (int w = 0; w < 2000; ++w) {
    std::string word;
    const size_t len = 1 + rng() % 16;
    for (size_t k = 0; k < len; ++k) word += letters[rng() % (w % 4 == 0 ? letters.size() : 34)];
    ASSERT_EQ(encode_ok(t, word), oracle.encode_word(word)) << word;
  }
  // Several words at once: the concatenation.
  const std::vector<std::string> words = {
      "armchair",   "sofa",         "livingroom",          "extinguisher",
      "thermostat", "refrigerator", "supercalifragilistic"};
  std::string text;
  Ids expected;
  for (const auto& w : words) {
    text += w + " ";
    const Ids ids = oracle.encode_word(w);
    expected.insert(expected.end(), ids.begin(), ids.end());
  }
  EXPECT_EQ(encode_ok(t, text), expected);
}

TEST(RealVocab, DecodeRoundTrip) {
  SKIP_WITHOUT_REAL_VOCAB();
  const BpeTokenizer& t = real();
  for (const Golden& g : kGoldens) {
    EXPECT_EQ(decode_ok(t, g.ids), words_with_spaces(t, g.text)) << g.text;
  }
  EXPECT_EQ(decode_ok(t, encode_ok(t, "a red sofa in the living room")),
            "a red sofa in the living room ");
  EXPECT_EQ(decode_ok(t, {220}), " ");  // the byte symbol of the space
}

TEST(RealVocab, ConcurrentEncodes) {
  SKIP_WITHOUT_REAL_VOCAB();
  std::vector<std::string> texts;
  for (size_t i = 0; i < 40; ++i) texts.emplace_back(kGoldens[i * 8].text);
  expect_concurrent_encodes_agree(real(), texts);
}

}  // namespace
}  // namespace sage::clip
