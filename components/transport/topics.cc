#include "components/transport/topics.h"

#include <array>

namespace sage::transport {
namespace {

#define SAGE_TOPIC_INFO(ident, name, type, qos, rate, producers, consumers, description) \
  TopicInfo{name, sage::msgs::MsgTraits<type>::kTypeName, QosProfile::qos, rate, producers,  \
            consumers, description},
constexpr std::array kTopics{SAGE_TOPIC_TABLE(SAGE_TOPIC_INFO)};
#undef SAGE_TOPIC_INFO

}  // namespace

std::span<const TopicInfo> all_topics() { return kTopics; }

const TopicInfo* find_topic(std::string_view name) {
  for (const auto& t : kTopics) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

}  // namespace sage::transport
