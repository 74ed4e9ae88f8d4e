#include "components/planning/tsplib.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace sage::planning {
namespace {

namespace fs = std::filesystem;

const fs::path kData = fs::path(SAGE_SHARED_DATA_DIR) / "tsplib";

constexpr const char* kAtsp3 =
    "NAME: tiny\n"
    "TYPE: ATSP\n"
    "COMMENT: three nodes\n"
    "DIMENSION: 3\n"
    "EDGE_WEIGHT_TYPE: EXPLICIT\n"
    "EDGE_WEIGHT_FORMAT: FULL_MATRIX\n"
    "EDGE_WEIGHT_SECTION\n"
    "9999 1.5 2e1\n"
    "3 9999\n"  // free layout: rows may wrap
    "4 -0.25 7 9999\n"
    "EOF\n";

std::string error_of(std::string_view text) {
  auto r = parse_tsplib(text, "t.atsp");
  EXPECT_FALSE(r.ok()) << "expected an error for:\n" << text;
  return r.ok() ? std::string() : r.error().message;
}

// A spec header + section line with a given body.
std::string with_body(const std::string& body, const std::string& type = "ATSP", int n = 2) {
  return "NAME: x\nTYPE: " + type + "\nDIMENSION: " + std::to_string(n) +
         "\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n" +
         body;
}

TEST(Tsplib, ParsesFullMatrixRowMajorWithRealValues) {
  auto r = parse_tsplib(kAtsp3, "t.atsp");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->name, "tiny");
  EXPECT_EQ(r->type, "ATSP");
  EXPECT_EQ(r->comment, "three nodes");
  ASSERT_EQ(r->dimension, 3);
  ASSERT_EQ(r->weights.size(), 9u);
  EXPECT_DOUBLE_EQ(r->weight(0, 1), 1.5);
  EXPECT_DOUBLE_EQ(r->weight(0, 2), 20.0);
  EXPECT_DOUBLE_EQ(r->weight(1, 0), 3.0);
  EXPECT_DOUBLE_EQ(r->weight(1, 2), 4.0);  // wrapped row
  EXPECT_DOUBLE_EQ(r->weight(2, 0), -0.25);
  EXPECT_DOUBLE_EQ(r->weight(2, 1), 7.0);
}

TEST(Tsplib, AcceptsCrlfSpacesAroundColonAndMissingEof) {
  std::string text =
      "NAME : crlf\r\nTYPE : ATSP\r\nDIMENSION : 2\r\nEDGE_WEIGHT_TYPE : EXPLICIT\r\n"
      "EDGE_WEIGHT_FORMAT : FULL_MATRIX \r\nEDGE_WEIGHT_SECTION\r\n0 1\r\n2 0\r\n";
  auto r = parse_tsplib(text, "c.atsp");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->name, "crlf");
  EXPECT_DOUBLE_EQ(r->weight(1, 0), 2.0);
}

TEST(Tsplib, NameDefaultsToFileStem) {
  std::string text = with_body("0 1 2 0\n");
  text.erase(0, text.find('\n') + 1);  // drop NAME
  auto r = parse_tsplib(text, "/some/dir/foo.atsp");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->name, "foo");
}

TEST(Tsplib, SopConsumesTheRepeatedDimension) {
  auto r = parse_tsplib(with_body("2\n0 5\n-1 0\nEOF\n", "SOP"), "s.sop");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->type, "SOP");
  ASSERT_EQ(r->weights.size(), 4u);
  EXPECT_DOUBLE_EQ(r->weight(0, 1), 5.0);
  EXPECT_DOUBLE_EQ(r->weight(1, 0), -1.0);
}

TEST(Tsplib, SopRepeatedDimensionMismatchNamesTheLine) {
  const std::string e = error_of(with_body("3\n0 5\n-1 0\n", "SOP"));
  EXPECT_NE(e.find("t.atsp:7:"), std::string::npos) << e;
  EXPECT_NE(e.find("differs from DIMENSION"), std::string::npos) << e;
  const std::string e2 = error_of(with_body("x\n0 5\n-1 0\n", "SOP"));
  EXPECT_NE(e2.find("t.atsp:7:"), std::string::npos) << e2;
}

TEST(Tsplib, TruncatedMatrixIsAnErrorWithCounts) {
  const std::string e = error_of(with_body("0 1\n2\n", "ATSP", 2));
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("expected 4 values"), std::string::npos) << e;
  EXPECT_NE(e.find("got 3"), std::string::npos) << e;
  EXPECT_NE(e.find("t.atsp:8:"), std::string::npos) << e;  // line of the last value
  // Truncated inside the header.
  const std::string e2 = error_of("NAME: x\nTYPE: ATSP\nDIMENSION: 2\n");
  EXPECT_NE(e2.find("no EDGE_WEIGHT_SECTION"), std::string::npos) << e2;
  EXPECT_NE(error_of("").find("no EDGE_WEIGHT_SECTION"), std::string::npos);
}

TEST(Tsplib, BadTokensNameTheirLine) {
  const std::string e = error_of(with_body("0 1\n2 abc\n"));
  EXPECT_NE(e.find("t.atsp:8:"), std::string::npos) << e;
  EXPECT_NE(e.find("'abc'"), std::string::npos) << e;
  const std::string inf = error_of(with_body("0 inf\n2 0\n"));
  EXPECT_NE(inf.find("non-finite"), std::string::npos) << inf;
  const std::string nan = error_of(with_body("0 nan\n2 0\n"));
  EXPECT_NE(nan.find("non-finite"), std::string::npos) << nan;
  const std::string extra = error_of(with_body("0 1\n2 0\n5\n"));
  EXPECT_NE(extra.find("t.atsp:9:"), std::string::npos) << extra;
  EXPECT_NE(extra.find("extra value"), std::string::npos) << extra;
}

TEST(Tsplib, HeaderErrors) {
  EXPECT_NE(error_of("NAME: x\nTYPE: ATSP\nDIMENSION: 0\n").find("t.atsp:3: DIMENSION"),
            std::string::npos);
  EXPECT_NE(error_of("DIMENSION: abc\n").find("positive integer"), std::string::npos);
  EXPECT_NE(error_of("DIMENSION: 2.5\n").find("positive integer"), std::string::npos);
  EXPECT_NE(error_of("DIMENSION: 20000\n").find("too large"), std::string::npos);
  EXPECT_NE(error_of("TYPE: CVRP\n").find("TYPE must be"), std::string::npos);
  EXPECT_NE(error_of("NAME: x\nFOO: 3\n").find("t.atsp:2: unknown TSPLIB key 'FOO'"),
            std::string::npos);
  EXPECT_NE(error_of("NAME: x\njust words\n").find("t.atsp:2: expected 'KEY : value'"),
            std::string::npos);
  EXPECT_NE(error_of("NAME: x\nEOF\n").find("EOF before EDGE_WEIGHT_SECTION"), std::string::npos);
  EXPECT_NE(error_of("TYPE: ATSP\nEDGE_WEIGHT_SECTION\n").find("before DIMENSION"),
            std::string::npos);
  EXPECT_NE(error_of("DIMENSION: 2\nEDGE_WEIGHT_SECTION\n").find("before TYPE"), std::string::npos);
  std::string upper_row = with_body("1\n");
  upper_row.replace(upper_row.find("FULL_MATRIX"), 11, "UPPER_ROW");
  EXPECT_NE(error_of(upper_row).find("FULL_MATRIX (the only supported format)"), std::string::npos);
  std::string euc = with_body("1\n");
  euc.replace(euc.find("EXPLICIT"), 8, "EUC_2D");
  EXPECT_NE(error_of(euc).find("must be EXPLICIT"), std::string::npos);
  EXPECT_NE(error_of("NAME: x\nNODE_COORD_SECTION\n").find("t.atsp:2: NODE_COORD_SECTION is not"),
            std::string::npos);
}

TEST(Tsplib, MissingFileNamesThePath) {
  auto r = load_tsplib_file("/nonexistent/dir/x.atsp");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/nonexistent/dir/x.atsp"), std::string::npos);
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("sage_tsplib_test_" + std::to_string(getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return path_ / name;
  }

 private:
  fs::path path_;
};

TEST(Tsplib, KnownValuesCsv) {
  TempDir dir;
  dir.write("optima.csv", "instance,dimension,optimal\nfoo,3,12.5\nbar,4,7\n");
  const fs::path inst = dir.write("foo.atsp", kAtsp3);
  auto table = load_known_values_csv((inst.parent_path() / "optima.csv").string());
  ASSERT_TRUE(table.ok()) << table.error().message;
  EXPECT_DOUBLE_EQ(table->at("foo"), 12.5);
  EXPECT_DOUBLE_EQ(table->at("bar"), 7.0);
  // Looked up by NAME first ("tiny" is absent), then by the file stem.
  auto v = find_known_value(inst.string(), "tiny", "optima.csv");
  ASSERT_TRUE(v.ok());
  ASSERT_TRUE(v->has_value());
  EXPECT_DOUBLE_EQ(**v, 12.5);
  auto none = find_known_value(inst.string(), "tiny", "no_such.csv");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());

  dir.write("bad.csv", "instance,value\nfoo,12\nbar,notanumber\n");
  auto bad = load_known_values_csv((inst.parent_path() / "bad.csv").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("bad.csv:3:"), std::string::npos) << bad.error().message;
  auto bad_lookup = find_known_value(inst.string(), "foo", "bad.csv");
  EXPECT_FALSE(bad_lookup.ok());
}

TEST(Tsplib, SharedAtspInstancesParseWithTheirDimensions) {
  if (!fs::is_directory(kData / "atsp")) GTEST_SKIP() << "no reference data at " << kData;
  std::ifstream csv(kData / "atsp" / "optima.csv");
  std::string line;
  std::getline(csv, line);  // header
  int count = 0;
  while (std::getline(csv, line)) {
    const std::string name = line.substr(0, line.find(','));
    const int dim = std::stoi(line.substr(line.find(',') + 1));
    auto r = load_tsplib_file((kData / "atsp" / (name + ".atsp")).string());
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->name, name);
    EXPECT_EQ(r->type, "ATSP");
    EXPECT_EQ(r->dimension, dim) << name;
    ++count;
  }
  EXPECT_EQ(count, 7);
  auto br17 = load_tsplib_file((kData / "atsp" / "br17.atsp").string());
  ASSERT_TRUE(br17.ok());
  EXPECT_DOUBLE_EQ(br17->weight(0, 1), 3.0);
  EXPECT_DOUBLE_EQ(br17->weight(16, 15), 8.0);
}

TEST(Tsplib, SharedSopInstancesParse) {
  if (!fs::is_directory(kData / "sop")) GTEST_SKIP() << "no reference data at " << kData;
  const std::pair<const char*, int> files[] = {
      {"ESC07", 9}, {"ESC11", 13}, {"ft53.1", 54}, {"rbg048a", 50}};
  for (const auto& [name, dim] : files) {
    const std::string path = (kData / "sop" / (std::string(name) + ".sop")).string();
    auto r = load_tsplib_file(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->type, "SOP");
    EXPECT_EQ(r->dimension, dim);
    auto known = find_known_value(path, r->name, "best_known.csv");  // NAME is "ESC07.sop"
    ASSERT_TRUE(known.ok()) << known.error().message;
    EXPECT_TRUE(known->has_value()) << name;
  }
}

}  // namespace
}  // namespace sage::planning
