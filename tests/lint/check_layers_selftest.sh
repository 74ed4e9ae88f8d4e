#!/usr/bin/env bash
# The layering check must fail on each kind of violation it exists for (so that it cannot
# pass by checking nothing): a core file including the simulator, a core file including DDS
# through the transport, production code including a test oracle, a directory in no layer;
# and pass on a tree that only points down.
set -u
check="$(dirname "$0")/check_layers.py"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
expect() {  # expect <0|1> <case name> <file> <line>
  rm -rf "$tmp/t"; mkdir -p "$tmp/t/$(dirname "$3")"; echo "$4" > "$tmp/t/$3"
  python3 "$check" "$tmp/t" >/dev/null 2>&1; rc=$?
  if [ "$rc" != "$1" ]; then echo "FAIL: $2: exit $rc, expected $1" >&2; exit 1; fi
  echo "ok: $2 (exit $rc)"
}
expect 1 "core includes sim/" components/mapping/a.cc '#include "sim/core/simulator.h"'
expect 1 "core includes the transport" components/explorer/a.h '#include "components/transport/endpoint.h"'
expect 1 "transport includes a node" components/transport/a.cc '#include "components/explorer_node/explorer_node.h"'
expect 1 "production code includes a test oracle" components/planning/a.cc '#include "components/planning/testing/reference_solvers.h"'
expect 1 "a directory in no layer" components/newthing/a.h '#include "components/common/time.h"'
expect 0 "a node includes the core and the transport" components/explorer_node/a.cc '#include "components/explorer/explorer.h"'
expect 0 "a unit test includes its oracle" components/planning/a_test.cc '#include "components/planning/testing/reference_solvers.h"'
