#!/usr/bin/env bash
# Fails when a core library (registered with `sage_library(... CORE)`) includes a
# DDS header or a generated message header, or links Cyclone DDS by name; and when a
# file of a core directory under components/ includes sim/ or platform/ (the core
# never knows the simulator or the vehicle: they are injected); and when a core header
# includes the YAML config loader (components/common/config.h) instead of
# components/common/config_fwd.h (a header that declares a config needs only the declarer's
# name; the .cc that defines declare_config() includes the loader).
# Usage: check_core_includes.sh DIR...
set -u
[ $# -gt 0 ] || { echo "check_core_includes: no core directories registered" >&2; exit 1; }
bad=0
for dir in "$@"; do
  [ -d "$dir" ] || { echo "missing core dir: $dir" >&2; bad=1; continue; }
  hits=$(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"](dds/|sage_msgs/|components/transport/|[a-z_]+_msgs\.h|builtin_interfaces\.h)' \
           --include='*.h' --include='*.hpp' --include='*.cc' --include='*.cpp' "$dir")
  if [ -n "$hits" ]; then
    echo "core library in $dir includes DDS / generated headers:" >&2
    echo "$hits" >&2
    bad=1
  fi
  case "$dir" in
    */components/*)
      hits=$(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"(sim|platform)/' \
               --include='*.h' --include='*.hpp' --include='*.cc' --include='*.cpp' "$dir")
      if [ -n "$hits" ]; then
        echo "core directory $dir includes sim/ or platform/ (inject it instead):" >&2
        echo "$hits" >&2
        bad=1
      fi;;
  esac
  hits=$(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"components/common/config\.h"' \
           --include='*.h' --include='*.hpp' "$dir")
  if [ -n "$hits" ]; then
    echo "core header in $dir includes the YAML loader (use components/common/config_fwd.h):" >&2
    echo "$hits" >&2
    bad=1
  fi
  if grep -qE 'CycloneDDS::|sage_msgs|sage_transport' "$dir/CMakeLists.txt" 2>/dev/null; then
    echo "core library $dir/CMakeLists.txt links DDS, sage_msgs or sage_transport" >&2
    bad=1
  fi
done
[ $bad = 0 ] && echo "checked $# core libraries: no DDS includes, no sim/ or platform/ in components/, no YAML loader in core headers"
exit $bad
