// sage-clip-server's DDS adapter: colour frames in (raw or JPEG/PNG CompressedImage), CLIP
// patch embeddings out; text queries in, query embeddings out; health; lockstep.
//
// Inputs:  rt/sage/camera/color (or .../compressed), rt/sage/clip/query; oracle backend also
//          rt/sage/sim/instance, rt/sage/sim/ground_truth and rt/sage/odometry.
// Outputs: rt/sage/clip/patches (stamped with the SOURCE frame's stamp and frame id),
//          rt/sage/clip/query_embedding (latched), rt/sage/clip/health (latched, 1 Hz).
//
// Real time: frames selected by the FrameSelector (components/clip/serving.h) wait in a
// drop-oldest queue of queue_depth frames for one encoder thread, so a slow encoder drops
// frames instead of queueing them without bound (counted in the health message).
// Lockstep: every simulator frame is processed in stamp order once its inputs are in
// (colour; for the oracle also instance image and odometry), selected frames are encoded
// synchronously, and the frame is acknowledged after its PatchEmbeddings_ was written, with
// Ack_.outputs = 1 when the frame has one (0 otherwise), so that a consumer in lockstep
// (sage-explorer) knows whether to wait for it.
#pragma once

#include "components/clip_node/server_config.h"
#include "components/transport/participant.h"

namespace sage::clip {

struct ClipNodeOptions {
  ClipServerConfig config;
  bool lockstep = false;
};

// Runs until SIGINT/SIGTERM. Returns the process exit code (2: the encoder could not be
// created, e.g. a missing model file).
int run_clip_node(const ClipNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::clip
