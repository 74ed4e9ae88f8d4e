// transport::node_main: common::tool_main plus the DDS flags (no DDS traffic).
#include "components/transport/node_main.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sage::transport {
namespace {

int run_node_main(const std::vector<std::string>& args, DomainOptions& dds,
                  std::vector<std::string>& rest) {
  std::string name = "test-node";
  std::vector<std::string> words = args;
  std::vector<char*> argv{name.data()};
  for (auto& a : words) argv.push_back(a.data());
  return node_main(
      static_cast<int>(argv.size()), argv.data(), {"test-node", "HELP\n"},
      [&](common::ArgCursor& a) {
        rest.push_back(a.current());
        return true;
      },
      [&](const DomainOptions& d) {
        dds = d;
        return kExitOk;
      });
}

TEST(NodeMain, TakesTheDdsFlagsAndHandsTheRestToTheParser) {
  DomainOptions dds;
  std::vector<std::string> rest;
  EXPECT_EQ(run_node_main({"start", "--domain", "17", "--lockstep", "--tag", "t1"}, dds, rest),
            kExitOk);
  EXPECT_EQ(dds.domain_id, 17u);
  EXPECT_EQ(dds.tag, "t1");
  EXPECT_EQ(rest, (std::vector<std::string>{"start", "--lockstep"}));
}

TEST(NodeMain, AMalformedDdsFlagIsAUsageError) {
  DomainOptions dds;
  std::vector<std::string> rest;
  EXPECT_EQ(run_node_main({"--domain", "x"}, dds, rest), kExitUsage);
  EXPECT_EQ(run_node_main({"--tag"}, dds, rest), kExitUsage);
  EXPECT_TRUE(rest.empty());
}

}  // namespace
}  // namespace sage::transport
