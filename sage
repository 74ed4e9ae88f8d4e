#!/usr/bin/env bash
# SAGE — the one entry point. `./sage --help` lists the verbs.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BUILD="${SAGE_BUILD_DIR:-$ROOT/build}"
BIN="$BUILD/bin"
PACKAGES_FILE="$ROOT/deploy/packages.txt"
JOBS="${SAGE_JOBS:-$(nproc 2>/dev/null || echo 2)}"

# Every process started from here uses the loopback profile unless told otherwise.
export SAGE_DDS_CONFIG="${SAGE_DDS_CONFIG:-file://$ROOT/deploy/dds/localhost.xml}"

die() { printf 'sage: %s\n' "$*" >&2; exit 1; }
say() { printf '\033[1msage:\033[0m %s\n' "$*" >&2; }

usage() {
  cat <<EOF
SAGE — Semantic-Aware Guided Exploration (language-conditioned drone exploration).

usage: ./sage <verb> [options]        ./sage <verb> --help for details

  demo       one simulated SAGE mission over DDS: metrics, objects found, top-down picture
  test       install, build and run every test (what CI runs)
  eval       batch evaluation: scenes x queries x planners x trials (lockstep, JSON + table)
  bench      performance benchmarks: transport, render, mapping, planning, tsp, sop
  sim        a simulated Starling 2 in real time on the current DDS domain (sage-sim --help)
  explorer   run the exploration process on the current DDS domain (sage-explorer --help)
  clip       CLIP: tokenize a text, embed a text, run the CLIP server (./sage clip --help)
  voxl       VOXL 2: the MPA bridge, the fake VOXL, DDS Security credentials (./sage voxl --help)
  mission    start / stop / add and remove queries / watch a mission, found objects as they
             happen (sage mission found --follow) over DDS (sage-mission --help)
  objects    the object instances of the running mission; --report DIR: its found objects
             as a page with their pictures; --map DIR --query TEXT: a saved map's instances
             ranked for a new query without flying (sage-mission objects --help)
  record     record the DDS topics into MCAP (rosbag2's format; Foxglove reads it);
             --info FILE: what a recording holds (sage-record --help)
  replay     republish a recording on its DDS topics, as recorded (sage-replay --help)
  view       the live console in a browser and a Foxglove WebSocket server, one port
             (sage-view --help; ./sage demo --view starts it beside the demo)
  tsp        solve a TSPLIB ATSP file (FULL_MATRIX): tour length as JSON
  sop        solve a TSPLIB sequential-ordering (.sop) file: cost as JSON
  topic      list the project's DDS topics, echo one (like 'ros2 topic echo')
  setup      install missing Debian packages, configure and build into build/
  build      configure and build only (no package install); --target aarch64 cross-builds
             the drone binaries for the VOXL 2
  help       this text

Environment:
  SAGE_DDS_DOMAIN   DDS domain id (default 0)
  SAGE_DDS_TAG      Cyclone discovery tag (default none)
  SAGE_DDS_CONFIG   Cyclone XML profile (default file://$ROOT/deploy/dds/localhost.xml)
  SAGE_BUILD_DIR    build directory (default $ROOT/build)
  SAGE_JOBS         parallel build/test jobs (default: number of cores)
  SAGE_LOG_LEVEL    trace|debug|info|warn|error (default info)
See README.md and docs/.
EOF
}

# ---------------------------------------------------------------- setup/build
# Host packages: every untagged line (`cross:` / `arm64:` lines are the cross-build's).
read_packages() { sed -e 's/#.*//' -e '/^[[:space:]]*[a-z0-9]*:/d' -e 's/[[:space:]]//g' "$PACKAGES_FILE" | grep -v '^$'; }

missing_packages() {
  local p
  for p in $(read_packages); do
    dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed$' \
      || echo "$p"
  done
}

install_packages() {
  local missing
  missing="$(missing_packages | tr '\n' ' ')"
  [ -z "${missing// /}" ] && return 0
  say "installing missing Debian packages: $missing"
  local sudo=""
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || die "not root and no sudo: install these yourself: $missing"
    sudo="sudo"
  fi
  # apt-get update when the package lists are missing or older than a day.
  if [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*_Packages*' -mmin -1440 2>/dev/null | head -1)" ]; then
    $sudo apt-get update -qq || die "apt-get update failed"
  fi
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends $missing \
    >/tmp/sage-apt.log 2>&1 || { tail -20 /tmp/sage-apt.log >&2; die "apt-get install failed (log: /tmp/sage-apt.log)"; }
  missing="$(missing_packages | tr '\n' ' ')"
  [ -z "${missing// /}" ] || die "still missing after install: $missing"
}

configure() {
  if [ ! -f "$BUILD/CMakeCache.txt" ]; then
    local gen=()
    command -v ninja >/dev/null && gen=(-G Ninja)
    say "configuring into $BUILD (RelWithDebInfo)"
    cmake -S "$ROOT" -B "$BUILD" "${gen[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null \
      || die "cmake configure failed"
  fi
}

build() {
  configure "$@"
  say "building ($JOBS jobs)"
  cmake --build "$BUILD" -j "$JOBS" || die "build failed (see the errors above)"
}

# Test tools from the npm registry (as apt installs packages), into build/node from
# tools/node/package-lock.json: Foxglove's @mcap/core, ROS 2 CDR decoder and WebSocket client
# (independent checks of our recordings and of sage-view) and playwright-core (drives Debian's
# chromium in the console test). Without node / npm / the registry those checks skip, saying why.
install_node_tools() {
  local dir="$BUILD/node"
  mkdir -p "$dir"
  cp "$ROOT/tools/node/package.json" "$ROOT/tools/node/package-lock.json" \
    "$ROOT"/tools/node/*.mjs "$dir/"
  command -v node >/dev/null && command -v npm >/dev/null || return 0
  if [ ! -f "$dir/node_modules/@mcap/core/package.json" ] ||
     ! cmp -s "$dir/package-lock.json" "$dir/node_modules/.package-lock.json.sage"; then
    say "installing the test tools (npm ci: @mcap/core, @foxglove/*, playwright-core) into $dir"
    if (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/tmp/sage-npm.log 2>&1); then
      cp "$dir/package-lock.json" "$dir/node_modules/.package-lock.json.sage"
    else
      say "npm ci failed (log: /tmp/sage-npm.log): the MCAP / Foxglove / browser checks will skip"
    fi
  fi
}

setup() { install_packages; build "$@"; install_node_tools; }

# Run a project binary from the build, building first when it is missing.
need_bin() {
  [ -x "$BIN/$1" ] || setup
  [ -x "$BIN/$1" ] || die "$1 was not built"
}

# ---------------------------------------------------------------- verbs
cmd_setup() {
  case "${1:-}" in -h|--help)
    echo "usage: ./sage setup   install missing packages from deploy/packages.txt (apt-get update"
    echo "                      only when needed), configure (RelWithDebInfo) and build into build/"
    return;;
  esac
  setup "$@"
}

# The drone's binaries, cross-compiled for the VOXL 2 (aarch64).
DRONE_TARGETS=(sage-voxl-bridge sage-explorer sage-mission sage-topic)

cross_packages() { sed -n -e 's/#.*//' -e 's/^[[:space:]]*cross:[[:space:]]*//p' "$PACKAGES_FILE"; }

cmd_build_aarch64() {
  local xbuild="${SAGE_CROSS_BUILD_DIR:-$ROOT/build-aarch64}"
  local sysroot="$xbuild/sysroot" missing="" p
  for p in $(cross_packages); do
    dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed$' || missing="$missing $p"
  done
  if [ -n "$missing" ]; then
    say "installing the cross toolchain:$missing"
    local sudo=""
    [ "$(id -u)" != 0 ] && sudo="sudo"
    # shellcheck disable=SC2086
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends $missing \
      >/tmp/sage-apt-cross.log 2>&1 || { tail -20 /tmp/sage-apt-cross.log >&2; die "apt-get install failed"; }
  fi
  say "arm64 sysroot in $sysroot (packages tagged arm64: in deploy/packages.txt)"
  "$ROOT/tools/cross/make-sysroot.sh" "$sysroot" || die "sysroot failed"
  if [ ! -f "$xbuild/CMakeCache.txt" ]; then
    say "configuring the aarch64 cross-build into $xbuild"
    cmake -S "$ROOT" -B "$xbuild" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_TOOLCHAIN_FILE="$ROOT/cmake/toolchains/aarch64-linux-gnu.cmake" \
      -DSAGE_SYSROOT="$sysroot" -DSAGE_DRONE_ONLY=ON -DSAGE_BUILD_SIM=OFF "$@" >/dev/null \
      || die "cmake configure (aarch64) failed"
  fi
  say "building ${DRONE_TARGETS[*]} for aarch64 ($JOBS jobs)"
  cmake --build "$xbuild" -j "$JOBS" --target "${DRONE_TARGETS[@]}" || die "cross-build failed"
  local t info
  for t in "${DRONE_TARGETS[@]}"; do
    info="$(file -b "$xbuild/bin/$t")"
    case "$info" in
      *"ARM aarch64"*) printf '  %-18s %6s  %s\n' "$t" "$(du -h "$xbuild/bin/$t" | cut -f1)" "${info%%,*}, ARM aarch64";;
      *) die "$t is not an aarch64 binary: $info";;
    esac
  done
  # Smoke test under user-mode emulation when it is there (Debian's qemu-user): each binary
  # starts, loads its libraries from the sysroot and prints its help.
  if command -v qemu-aarch64 >/dev/null; then
    for t in "${DRONE_TARGETS[@]}"; do
      qemu-aarch64 -L "$sysroot" "$xbuild/bin/$t" --help >/dev/null 2>&1 \
        || die "$t does not start under qemu-aarch64 -L $sysroot"
    done
    say "all ${#DRONE_TARGETS[@]} start under qemu-aarch64 (--help)"
  else
    say "qemu-aarch64 not installed (Debian qemu-user): emulated smoke test skipped"
  fi
  say "aarch64 binaries in $xbuild/bin (docs/operations.md: installing them on the VOXL 2)"
}

cmd_build() {
  case "${1:-}" in -h|--help)
    echo "usage: ./sage build [cmake -D options]   configure (first time) and build; no apt"
    echo "       ./sage build --target aarch64 [cmake -D options]"
    echo "           cross-compile the drone binaries (${DRONE_TARGETS[*]}) for the VOXL 2"
    echo "           with Debian's g++-aarch64-linux-gnu (installed if missing) against an arm64"
    echo "           sysroot made from Debian's packages (tools/cross/make-sysroot.sh) into"
    echo "           build-aarch64/ (SAGE_CROSS_BUILD_DIR); checks the results are aarch64 ELF"
    return;;
  esac
  if [ "${1:-}" = "--target" ]; then
    case "${2:-}" in
      aarch64|arm64) shift 2; cmd_build_aarch64 "$@"; return;;
      *) die "--target: only aarch64 is supported (got '${2:-}')";;
    esac
  fi
  build "$@"
}

cmd_voxl() {
  case "${1:-}" in
    bridge) shift; cmd_solver sage-voxl-bridge "$@";;
    fake) shift; cmd_solver sage-fake-voxl "$@";;
    credentials) shift; exec "$ROOT/deploy/security/make-credentials.sh" "$@";;
    ""|-h|--help)
      echo "usage: ./sage voxl bridge [--mpa-root DIR] [--config FILE] ...   the VOXL 2 bridge (sage-voxl-bridge --help)"
      echo "       ./sage voxl fake [--mpa-root DIR] [--scene SPEC] ...      the simulator behind Starling 2 MPA pipes (sage-fake-voxl --help)"
      echo "       ./sage voxl credentials --out DIR ...                    DDS Security CA + identities + permissions (docs/security.md)"
      echo "See docs/voxl.md and docs/operations.md.";;
    *) die "voxl: unknown sub-command '$1' (bridge | fake | credentials)";;
  esac
}

cmd_test() {
  case "${1:-}" in -h|--help)
    cat <<EOF
usage: ./sage test [ctest options]
Installs missing packages, builds, and runs every test with CTest in parallel
($JOBS jobs). Extra options go to ctest, e.g. './sage test -R transport' or '-L unit'.
Exits non-zero when any test fails. .ci/run calls exactly './sage test'.
EOF
    return;;
  esac
  setup
  say "running tests"
  ctest --test-dir "$BUILD" -j "$JOBS" --output-on-failure --timeout 600 "$@"
}

cmd_demo() {
  case "${1:-}" in -h|--help)
    cat <<EOF
usage: ./sage demo [--scene SPEC] [--query Q] [--planner P] [--seed K] [--view [--port P]]
                   [--transport]
Builds if needed, then runs one simulated SAGE mission as separate processes
over DDS on a private domain, in lockstep: sage-sim renders the house and flies
the vehicle, sage-clip-server embeds its colour frames with the oracle encoder
(SIMULATED perception: ground-truth instances, docs/clip.md), and sage-explorer
maps the house, steers by CLIP similarity to the query (default chair) and plans
until no frontier is left. Then the evaluator prints the paper's metrics table,
the coverage table, the objects the explorer found matched to the ground truth,
and writes a top-down picture with them (build/demo/run_pictures/*.png).
  --scene SPEC   builtin:apartment (default) | builtin:house | builtin:office | gen:<seed> |
                 procthor:<house.json>[,assets=<db.json>]
  --planner P    sage (default) | sage-paper (the paper's method exactly, without the
                 rules docs/sage.md "Beyond the paper" adds) | falcon (geometric, ignores
                 the query) | semantics (the paper's similarity-only ablation) | scripted
                 (a seeded room tour, the evaluator's test driver)
  --view         also start sage-view, the live console (3-D map, trajectory, markers,
                 camera, status, found objects, a query box; docs/viewer.md), and print its
                 URL (http://127.0.0.1:8765/, or --port P); open it in a browser, or connect
                 the Foxglove app to ws://127.0.0.1:8765. It comes up 5 s before the mission
                 and stays up 120 s after it (Ctrl-C ends it).
  --transport    instead, the transport demo: synthetic depth + odometry between
                 processes, checked bit-exact, malformed inputs rejected, topic echo
EOF
    return;;
  esac
  local scene="builtin:apartment" query="chair" seed=1 transport=0 planner=sage view=()
  local port=8765
  while [ $# -gt 0 ]; do
    case "$1" in
      --scene) scene="${2:?--scene needs a value}"; shift 2;;
      --planner) planner="${2:?--planner needs a value}"; shift 2;;
      --query) query="${2:?--query needs a value}"; shift 2;;
      --seed) seed="${2:?--seed needs a value}"; shift 2;;
      --transport) transport=1; shift;;
      --view) view=(--view-port "$port"); shift;;
      --port) port="${2:?--port needs a value}"; [ ${#view[@]} -gt 0 ] && view=(--view-port "$port"); shift 2;;
      *) die "demo: unknown option '$1' (see ./sage demo --help)";;
    esac
  done
  if [ $transport = 1 ]; then demo_transport; return; fi
  need_bin sage-eval
  say "demo: one lockstep mission on $scene, query '$query', planner $planner;"
  say "demo: sage-sim, the planner (and for sage / semantics sage-clip-server) run as separate"
  say "demo: processes over DDS on a private domain"
  rm -rf "$BUILD/demo"
  [ ${#view[@]} -gt 0 ] && need_bin sage-view
  "$BIN/sage-eval" --scene "$scene" --query "$query" --planner "$planner" --trials 1 --seed "$seed" \
    --out "$BUILD/demo/run.json" "${view[@]}"
  local pic objects
  pic="$(ls "$BUILD"/demo/run_pictures/*.png 2>/dev/null | head -1)"
  objects="$(ls "$BUILD"/demo/run_pictures/*_objects.md 2>/dev/null | head -1)"
  if [ -n "$objects" ]; then  # the 15 most similar instances and the summary line
    echo; head -n 19 "$objects"
    [ "$(wc -l < "$objects")" -gt 21 ] && echo "| ... |"
    echo; tail -n 1 "$objects"; echo
  fi
  say "demo: results $BUILD/demo/run.json, table $BUILD/demo/run.md"
  [ -n "$objects" ] && say "demo: objects found $objects"
  [ -n "$pic" ] && say "demo: top-down picture $pic (found instances outlined in blue)"
}

demo_transport() {
  need_bin sage-test-publisher; need_bin sage-topic; need_bin sage-test-subscriber
  local seconds=4
  export SAGE_DDS_DOMAIN="${SAGE_DDS_DOMAIN:-$(( 100 + $$ % 100 ))}"
  export SAGE_DDS_TAG="${SAGE_DDS_TAG:-sage-demo-$$}"
  say "demo: transport pipeline: publisher -> DDS -> checking subscriber + topic echo"
  say "demo: domain $SAGE_DDS_DOMAIN, tag $SAGE_DDS_TAG"
  local count=$(( seconds * 15 ))
  "$BIN/sage-test-subscriber" --expect "$count" --malformed --timeout-s $(( seconds + 20 )) &
  local sub=$!
  "$BIN/sage-test-publisher" --rate-hz 15 --count "$count" --malformed --wait-readers 1 \
    --linger-s 3 &
  local pub=$!
  trap 'kill $pub $sub 2>/dev/null || true' EXIT
  sleep 1.5
  say "demo: sage topic echo rt/sage/camera/depth --count 2"
  "$BIN/sage-topic" echo rt/sage/camera/depth --count 2 --timeout-s 10
  say "demo: sage topic echo rt/sage/odometry --count 1"
  "$BIN/sage-topic" echo rt/sage/odometry --count 1 --timeout-s 10
  local rc=0
  wait $sub || rc=$?
  wait $pub || true
  trap - EXIT
  [ $rc = 0 ] && say "demo: OK" || die "demo: subscriber reported a failure (exit $rc)"
}

cmd_eval() {
  case "${1:-}" in -h|--help)
    need_bin sage-eval
    "$BIN/sage-eval" --help
    echo "(./sage eval writes to build/eval/run.json unless --out is given)"
    return;;
  esac
  need_bin sage-eval
  local has_out=0 a
  for a in "$@"; do [ "$a" = "--out" ] && has_out=1; done
  if [ $has_out = 0 ]; then set -- "$@" --out "$BUILD/eval/run.json"; fi
  "$BIN/sage-eval" "$@"
}

# The bench suites, one table: suite | binary | arguments before the user's | what it measures
# (the help below is printed from it; 'ratio' > 1 means SAGE beats the named baseline).
BENCH_SUITES=(
  "transport|sage-bench-transport||640x480 depth and RGB latency/throughput through SAGE's transport vs ddsperf (cyclonedds-tools) on the same machine"
  "render|sage-bench-render||Embree RGB-D rendering frames/s vs a brute-force caster"
  "mapping|sage-bench-mapping||640x480 depth integration ms/frame (stride 1 and 4) and ESDF update vs OctoMap's insertPointCloud on the same frames and poses"
  "planning|sage-bench-planning||frontier, decomposition, graph update and activation times per frame along a scripted tour (p50/p95/max) vs from-scratch recomputation, then the replanning latency per stage over a whole FALCON mission (in-process lockstep) vs the 30 ms budget, and the FTU baseline's cycle (oracle detector in-process) vs FALCON's from the same run"
  "tsp|sage-bench-solvers|--suite tsp|ATSP solver on TSPLIB instances (gap to the optimum, time) and exploration-size instances vs the exact solver"
  "sop|sage-bench-solvers|--suite sop|SOP solver on TSPLIB instances vs best-known costs"
  "record|sage-bench-record||MCAP recording: sage-record's CPU share in a real-time SAGE mission (beside the explorer's) and its write throughput (zstd, uncompressed) on that mission's messages vs cp of the same bytes on the same disk"
  "clip|sage-bench-clip||CLIP ViT-B/32 (random weights, full size) images/s and texts/s of the server's LibTorch encoder vs PyTorch running the same module"
)

cmd_bench() {
  local suite="${1:-}" row name bin pre what
  case "$suite" in
    ""|-h|--help)
      echo "usage: ./sage bench <suite> [options]     (./sage bench <suite> --help: its options)"
      echo "Suites (each writes build/bench/<suite>.json and prints a table; 'ratio' > 1 means"
      echo "SAGE beats the baseline measured in the same run):"
      for row in "${BENCH_SUITES[@]}"; do
        IFS='|' read -r name bin pre what <<<"$row"
        echo "$what" | fold -s -w 76 | sed -e "1s/^/$(printf '  %-11s ' "$name")/" -e '2,$s/^/              /'
      done
      return;;
  esac
  shift
  for row in "${BENCH_SUITES[@]}"; do
    IFS='|' read -r name bin pre what <<<"$row"
    [ "$name" = "$suite" ] || continue
    need_bin "$bin"
    if [ "$name" = transport ]; then command -v ddsperf >/dev/null || install_packages; fi
    # shellcheck disable=SC2086  # $pre is a fixed word list from the table
    "$BIN/$bin" $pre --out "$BUILD/bench/$name.json" "$@"
    return
  done
  die "bench: unknown suite '$suite' (see ./sage bench --help)"
}

cmd_topic() {
  need_bin sage-topic
  exec "$BIN/sage-topic" "${@:---help}"
}

cmd_clip() {
  local sub="${1:-}"
  case "$sub" in ""|-h|--help)
    need_bin sage-clip
    "$BIN/sage-clip" --help
    echo "  server [options]"
    echo "        run sage-clip-server on the current DDS domain (./sage clip server --help)"
    echo "Without --vocab or \$SAGE_CLIP_VOCAB, ../shared/data/clip/ is used when present. See docs/clip.md."
    return;;
  esac
  shift
  local vocab_default="$ROOT/../shared/data/clip/bpe_simple_vocab_16e6.txt.gz"
  if [ -z "${SAGE_CLIP_VOCAB:-}" ] && [ -f "$vocab_default" ]; then
    export SAGE_CLIP_VOCAB="$vocab_default"
  fi
  case "$sub" in
    tokenize|embed) need_bin sage-clip; exec "$BIN/sage-clip" "$sub" "$@";;
    server) need_bin sage-clip-server; exec "$BIN/sage-clip-server" "$@";;
    *) die "clip: unknown command '$sub' (see ./sage clip --help)";;
  esac
}

# ./sage sim: the simulator as a first-class process: a simulated Starling 2 in real time on
# the current DDS domain, for ./sage explorer + ./sage mission start (README, "Fly it
# yourself"). A mission ends the simulation (and scores it); the time limit is an hour.
cmd_sim() {
  need_bin sage-sim
  case "${1:-}" in -h|--help)
    "$BIN/sage-sim" --help
    echo "(./sage sim runs in real time with --max-mission-s 3600 unless given; Ctrl-C ends it)"
    return;;
  esac
  local has_max=0 a
  for a in "$@"; do [ "$a" = "--max-mission-s" ] && has_max=1; done
  [ $has_max = 0 ] && set -- "$@" --max-mission-s 3600
  exec "$BIN/sage-sim" "$@"
}

# ./sage mission|tsp|sop ...: thin wrappers of the CLIs (their --help lists the options).
cmd_solver() {
  local bin="$1"; shift
  need_bin "$bin"
  exec "$BIN/$bin" "$@"
}

verb="${1:-help}"
[ $# -gt 0 ] && shift
case "$verb" in
  -h|--help|help) usage;;
  setup) cmd_setup "$@";;
  build) cmd_build "$@";;
  test) cmd_test "$@";;
  demo) cmd_demo "$@";;
  eval) cmd_eval "$@";;
  bench) cmd_bench "$@";;
  topic) cmd_topic "$@";;
  mission) cmd_solver sage-mission "$@";;
  objects) cmd_solver sage-mission objects "$@";;
  record) cmd_solver sage-record "$@";;
  replay) cmd_solver sage-replay "$@";;
  view) cmd_solver sage-view "$@";;
  explorer) cmd_solver sage-explorer "$@";;
  sim) cmd_sim "$@";;
  voxl) cmd_voxl "$@";;
  clip) cmd_clip "$@";;
  tsp) cmd_solver sage-tsp "$@";;
  sop) cmd_solver sage-sop "$@";;
  *) usage >&2; die "unknown verb '$verb'";;
esac
