// The mission options as command-line flags, written once for every tool that takes them
// (sage-mission start, sage-explorer --start, sage-eval): --keep-out BOX (repeatable),
// --budget-s S, --mode map|search, --count N. Core, no DDS.
#pragma once

#include <string>
#include <vector>

#include "components/common/args.h"
#include "components/mission/mission.h"

namespace sage::mission {

// When the cursor is on one of the mission options: reads its value into `r` and returns
// true; else false (the caller's own flags). Throws std::invalid_argument for a malformed
// value ("--keep-out: task box '1,2,3': 3 numbers, ..."). Validation of the whole request is
// mission::validate()'s.
bool parse_mission_option(common::ArgCursor& a, MissionRequest& r);

// The same options of `r` as flags (only those that differ from the defaults), for passing
// a request on to another tool; parse_mission_option() reads them back exactly.
std::vector<std::string> mission_option_flags(const MissionRequest& r);

}  // namespace sage::mission
