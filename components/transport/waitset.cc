#include "components/transport/waitset.h"

namespace sage::transport {

WaitSet::WaitSet(const Participant& p)
    : waitset_(check(dds_create_waitset(p.get()), "dds_create_waitset")),
      guard_(check(dds_create_guardcondition(p.get()), "dds_create_guardcondition")) {
  check(dds_waitset_attach(waitset_.get(), guard_.get(), kWakeId), "attach guard");
}

void WaitSet::attach(const RawReader& reader, int64_t id) {
  Entity cond(check(dds_create_readcondition(reader.get(), DDS_ANY_STATE),
                    "dds_create_readcondition"));
  check(dds_waitset_attach(waitset_.get(), cond.get(), id), "dds_waitset_attach");
  conditions_.push_back(std::move(cond));
}

void WaitSet::wake() { dds_set_guardcondition(guard_.get(), true); }
void WaitSet::clear_wake() { dds_set_guardcondition(guard_.get(), false); }

std::vector<int64_t> WaitSet::wait(std::chrono::nanoseconds timeout) {
  dds_attach_t xs[32];
  dds_return_t n = dds_waitset_wait(waitset_.get(), xs, 32, to_dds(timeout));
  check(n, "dds_waitset_wait");
  std::vector<int64_t> ids;
  for (dds_return_t i = 0; i < n && i < 32; ++i) ids.push_back(static_cast<int64_t>(xs[i]));
  return ids;
}

}  // namespace sage::transport
