#!/usr/bin/env bash
# A SAGE mission on the fake VOXL (issue [W2 1/7], docs/sage.md "Patches in real time"): the
# simulator behind Starling 2 MPA pipes (ToF 240x180 and a hi-res colour camera 3 cm beside
# it, each on its own stamps), the VOXL bridge, the CLIP server on the bridge's JPEG stream
# with the real LibTorch encoder (a seeded random-weight ViT-B/32 generated locally: the
# similarities mean nothing, the timing, stamps and projection are real) and the explorer
# planning SAGE with the colour mount the bridge derives from the extrinsics. Prints the share
# of patch grids the explorer fused, by rejection reason.
#
# usage: tools/eval/fake_voxl_sage.sh [--duration-s S] [--scene SPEC] [--model FILE.pt]
#                                     [--out DIR] [--no-color-mount]
# (--no-color-mount: the explorer is not told the colour camera's mount, as before the
# explorer had one; SAGE_BUILD_DIR=<dir> runs the binaries of another build.)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="${SAGE_BUILD_DIR:-$ROOT/build}/bin"
DURATION=60
SCENE=builtin:apartment
MODEL=""
OUT=/tmp/sage-fake-voxl-sage
MOUNT=1
while [ $# -gt 0 ]; do
  case "$1" in
    --no-color-mount) MOUNT=0; shift;;
    --duration-s) DURATION="$2"; shift 2;;
    --scene) SCENE="$2"; shift 2;;
    --model) MODEL="$2"; shift 2;;
    --out) OUT="$2"; shift 2;;
    -h|--help) sed -n '2,12p' "$0"; exit 0;;
    *) echo "unknown option $1" >&2; exit 2;;
  esac
done
VOCAB="${SAGE_CLIP_VOCAB:-$ROOT/../shared/data/clip/bpe_simple_vocab_16e6.txt.gz}"
[ -f "$VOCAB" ] || { echo "no CLIP vocabulary at $VOCAB (set SAGE_CLIP_VOCAB)" >&2; exit 2; }
if [ -z "$MODEL" ]; then
  DIR="${SAGE_BUILD_DIR:-$ROOT/build}/clip-models"
  /usr/bin/python3 "$ROOT/tools/clip/make_test_model.py" --preset vit-b-32 --seed 1 --out "$DIR" \
    --checkpoints none >&2
  MODEL="$DIR/vit-b-32-seed1/model.pt"
fi
rm -rf "$OUT"; mkdir -p "$OUT"
export SAGE_DDS_DOMAIN="${SAGE_DDS_DOMAIN:-$((100 + RANDOM % 100))}"
export SAGE_DDS_TAG="fakevoxlsage$$"
export SAGE_DDS_CONFIG="${SAGE_DDS_CONFIG:-file://$ROOT/deploy/dds/localhost.xml}"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

"$BIN/sage-fake-voxl" --mpa-root "$OUT/mpa" --scene "$SCENE" --seed 1 \
  --duration-s "$((DURATION + 20))" --summary-out "$OUT/fake.json" > "$OUT/fake.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do grep -q "serving tof_pc" "$OUT/fake.log" && break; sleep 0.2; done
"$BIN/sage-voxl-bridge" --mpa-root "$OUT/mpa" --config "$ROOT/platform/voxl/config/fake_voxl_bridge.yaml" \
  --extrinsics "$OUT/mpa/extrinsics.conf" --run-for-s "$((DURATION + 30))" > "$OUT/bridge.log" 2>&1 &
pids+=($!)
for _ in $(seq 150); do grep -q "connected to 'vvhub_body_wrt_local'" "$OUT/bridge.log" && break; sleep 0.2; done
# The colour mount the bridge derived from the extrinsics, for the explorer.
mount="$(grep -o 'color_camera_position_body_m: \[[^]]*\] and color_camera_pitch_down_deg: [-0-9.]*' "$OUT/bridge.log" | head -1 || true)"
if [ -z "$mount" ] && [ "$MOUNT" = 1 ]; then
  echo "the bridge logged no colour mount" >&2; cat "$OUT/bridge.log" >&2; exit 1
fi
pos="$(echo "$mount" | sed 's/.*\(\[[^]]*\]\).*/\1/')"
pitch="$(echo "$mount" | sed 's/.*pitch_down_deg: //')"
{ cat "$ROOT/platform/voxl/config/fake_voxl_explorer.yaml"
  if [ "$MOUNT" = 1 ]; then
    echo "color_camera_same_as_depth: false"
    echo "color_camera_position_body_m: $pos"
    echo "color_camera_pitch_down_deg: $pitch"
  fi; } > "$OUT/explorer.yaml"
"$BIN/sage-clip-server" --backend libtorch --model "$MODEL" --vocab "$VOCAB" --input compressed \
  > "$OUT/clip.log" 2>&1 &
pids+=($!)
"$BIN/sage-explorer" --config "$OUT/explorer.yaml" --start --box -0.2,-0.2,0,12.2,10.2,2.8 \
  --planner sage --query chair > "$OUT/explorer.log" 2>&1 &
explorer=$!
pids+=($explorer)
sleep "$DURATION"
"$BIN/sage-mission" stop > /dev/null 2>&1 || true
sleep 3
kill "$explorer" 2>/dev/null || true
sleep 1
line="$(grep -o 'patch frames fused, [0-9]* rejected' "$OUT/explorer.log" | tail -1 || true)"
fused="$(grep -o '[0-9]* patch frames fused' "$OUT/explorer.log" | tail -1 | cut -d' ' -f1 || true)"
rejected="$(echo "$line" | grep -o '[0-9]* rejected' | cut -d' ' -f1 || true)"
echo "fake VOXL SAGE mission, $DURATION s on $SCENE (logs in $OUT):"
echo "  colour mount from the extrinsics: $pos, pitch $pitch deg"
if [ -n "$fused" ] && [ -n "$rejected" ]; then
  total=$((fused + rejected))
  echo "  patch grids fused: $fused of $total ($(awk -v f="$fused" -v t="$total" 'BEGIN{printf "%.1f", t ? 100*f/t : 0}') %)"
  grep 'patch frames rejected,' "$OUT/explorer.log" | sed 's/.*patch frames rejected, /  rejected, /' || true
else
  echo "  the explorer reported no patch statistics (see $OUT/explorer.log)"; exit 1
fi
