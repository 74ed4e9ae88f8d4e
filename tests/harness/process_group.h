// The multi-process test harness: components/process (process groups on a private DDS domain
// and tag, output captured, always cleaned up) under the names the tests use.
#pragma once

#include "components/process/process_group.h"

namespace sage::testing {

using DdsTestEnv = process::PrivateDdsEnv;
using process::Process;
using process::ProcessGroup;
using process::ProcessResult;

}  // namespace sage::testing
