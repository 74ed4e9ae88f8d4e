// The CLIP server's input streams put in order (core, no DDS): which colour frames are
// encoded (FrameSelector), and - for the simulation oracle - the pairing of each selected
// colour frame with the instance image of the same stamp and the pose at that stamp.
//
// Lockstep: every simulator frame is taken in stamp order once its inputs are in (colour; for
// the oracle also the instance image and an odometry at or after its stamp). A frame's
// selection is decided at its first sample (colour or instance), so unselected frames are
// never converted (two ~1 MB copies per camera frame saved).
// Real time: selection first (an unselected frame is never converted); oracle frames wait for
// their instance image, at most pairing_horizon; the rest go straight to the encoder queue.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/clip/serving.h"
#include "components/common/image.h"
#include "components/common/time.h"

namespace sage::clip {

// One colour frame on its way to the encoder.
struct CameraFrame {
  common::Time stamp;
  std::string frame_id;
  common::Image rgb;
  std::optional<common::Image> instance;             // oracle
  std::optional<Eigen::Vector3d> camera_position_m;  // oracle
  std::chrono::steady_clock::time_point received;
};

// A lockstep frame, ready: what to encode (nothing when the frame has no colour image, was
// not selected or failed conversion) and whether it was dropped (an oracle frame without a
// usable instance image).
struct LockstepFrame {
  std::optional<CameraFrame> encode;
  bool dropped = false;
};

class FrameSync {
 public:
  // oracle: frames need their instance image and pose; pairing_horizon: real time, how long a
  // selected frame waits for its partner.
  FrameSync(const FrameSelectionConfig& selection, bool oracle, bool lockstep,
            common::Duration pairing_horizon = common::Duration::from_seconds(2.0));

  // A colour frame arrived; `make` converts (decodes) it, nullopt when that fails. Real time
  // without the oracle: the converted frame to queue for the encoder (nullopt: not selected or
  // not convertible); otherwise it is kept here.
  std::optional<CameraFrame> on_colour(common::Time stamp,
                                       const std::function<std::optional<CameraFrame>()>& make);
  // An instance image arrived (oracle); `convert` returns nullopt when it is unusable.
  void on_instance(common::Time stamp,
                   const std::function<std::optional<common::Image>()>& convert);
  // An odometry message arrived (valid or not): poses up to `stamp` are in.
  void on_odometry(common::Time stamp);

  // Lockstep: the frame announced at `stamp` (with colour images or not), once its inputs
  // are in - then it and everything older is taken out; nullopt while it must wait.
  std::optional<LockstepFrame> take_lockstep(common::Time stamp, bool has_color);
  // Lockstep: inputs of frames never announced (a simulator restarted, frames before the
  // node registered) are bounded to `max_frames`.
  void trim(size_t max_frames = 64);

  // Real time, oracle: the selected frames paired with their instance image since the last
  // call (to queue), frames whose partner did not come within the horizon or was unusable
  // counted in `dropped`. Nothing is paired before `ground_truth_ready`.
  std::vector<CameraFrame> take_paired(bool ground_truth_ready, uint64_t& dropped);
  bool has_pending() const { return !pending_.empty(); }

  // Frames that arrived after a newer one had been decided (lockstep; a warning each).
  uint64_t out_of_order() const { return out_of_order_; }
  const FrameSelector& selector() const { return selector_; }

 private:
  bool select_lockstep(int64_t ns);

  FrameSelector selector_;
  bool oracle_, lockstep_;
  int64_t horizon_ns_;
  std::map<int64_t, CameraFrame> pending_;                     // real time, oracle
  std::map<int64_t, std::optional<common::Image>> instances_;  // oracle, by stamp
  std::map<int64_t, std::optional<CameraFrame>> colour_;       // lockstep, by stamp
  std::map<int64_t, bool> selected_;                           // lockstep: decided stamps
  int64_t newest_decided_ns_ = std::numeric_limits<int64_t>::min();
  int64_t newest_odom_ns_ = std::numeric_limits<int64_t>::min();
  uint64_t out_of_order_ = 0;
};

}  // namespace sage::clip
