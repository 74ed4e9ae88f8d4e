#include "components/transport/qos.h"

namespace sage::transport {

std::string_view to_string(QosProfile p) {
  switch (p) {
    case QosProfile::kSensor:
      return "sensor";
    case QosProfile::kStream:
      return "stream";
    case QosProfile::kLatched:
      return "latched";
    case QosProfile::kRequests:
      return "requests";
    case QosProfile::kEvents:
      return "events";
    case QosProfile::kCommand:
      return "command";
  }
  return "?";
}

std::string_view describe(QosProfile p) {
  switch (p) {
    case QosProfile::kSensor:
      return "reliable, volatile, keep-last 2, write timeout 20 ms = dropped frame";
    case QosProfile::kStream:
      return "reliable, volatile, keep-last 10";
    case QosProfile::kLatched:
      return "reliable, transient-local, keep-last 1";
    case QosProfile::kRequests:
      return "reliable, transient-local, keep-last 16";
    case QosProfile::kEvents:
      return "reliable, transient-local, keep-last 256";
    case QosProfile::kCommand:
      return "reliable, volatile, keep-last 32";
  }
  return "?";
}

Qos make_qos(QosProfile p) {
  Qos q;
  switch (p) {
    case QosProfile::kSensor:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(20));
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 2);
      break;
    case QosProfile::kStream:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 10);
      break;
    case QosProfile::kLatched:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(500));
      dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
    case QosProfile::kRequests:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(500));
      dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 16);
      // What a late joiner is sent of a transient-local writer's history is bounded by the
      // durability service's history in Cyclone (default keep-last 1).
      dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, 16, DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
      break;
    case QosProfile::kEvents:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(500));
      dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 256);
      dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, 256, DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
      break;
    case QosProfile::kCommand:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 32);
      break;
  }
  return q;
}

}  // namespace sage::transport
