// The project's QoS profiles, declared once. Every topic in topics.h names one.
#pragma once

#include <string_view>

#include "components/transport/dds.h"

namespace sage::transport {

enum class QosProfile {
  // Large camera-like streams (images, patch embeddings): reliable, keep-last 2,
  // volatile; a write blocked > 20 ms is a dropped frame, counted, never fatal.
  kSensor,
  // Small periodic state (odometry, clock, setpoints, heartbeats): reliable,
  // keep-last 10, volatile.
  kStream,
  // Latched state (camera info, status, ground truth, trajectories, maps):
  // reliable, transient-local, keep-last 1, so late joiners get the last value.
  kLatched,
  // Latched requests and their answers (text queries, query embeddings): reliable,
  // transient-local, keep-last 16, so that several queries sent at once all reach a reader,
  // and a late joiner gets the last 16.
  kRequests,
  // Events a late joiner wants all of (found objects): reliable, transient-local, keep-last 256.
  kEvents,
  // Commands and acknowledgements: reliable, keep-last 32, volatile; writers
  // wait for their readers before sending.
  kCommand,
};

std::string_view to_string(QosProfile p);
std::string_view describe(QosProfile p);  // one line, for docs and `sage topic list`
Qos make_qos(QosProfile p);               // writer and reader QoS are the same

}  // namespace sage::transport
