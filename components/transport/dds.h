// Thin RAII layer over the Cyclone DDS C API (0.10). Everything that touches
// dds_* lives in the transport library or in a component's DDS adapter; core
// libraries never include this header (see tests/lint/check_core_includes.sh).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include <dds/dds.h>

namespace sage::transport {

// A DDS call failed in a way the caller cannot recover from locally.
class DdsError : public std::runtime_error {
 public:
  DdsError(std::string_view what, dds_return_t rc);
  dds_return_t code() const { return rc_; }

 private:
  dds_return_t rc_;
};

// Throws DdsError when rc < 0; returns rc otherwise (entities are positive handles).
dds_return_t check(dds_return_t rc, std::string_view what);

// Move-only owner of a dds_entity_t; dds_delete on destruction.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  ~Entity() { reset(); }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& o) noexcept : e_(std::exchange(o.e_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      e_ = std::exchange(o.e_, 0);
    }
    return *this;
  }
  void reset();
  dds_entity_t get() const { return e_; }
  explicit operator bool() const { return e_ > 0; }

 private:
  dds_entity_t e_ = 0;
};

// Owner of a dds_qos_t.
class Qos {
 public:
  Qos() : q_(dds_create_qos()) {}
  ~Qos() {
    if (q_) dds_delete_qos(q_);
  }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&& o) noexcept : q_(std::exchange(o.q_, nullptr)) {}
  Qos& operator=(Qos&& o) noexcept {
    std::swap(q_, o.q_);
    return *this;
  }
  dds_qos_t* get() const { return q_; }

 private:
  dds_qos_t* q_;
};

inline dds_duration_t to_dds(std::chrono::nanoseconds d) {
  return static_cast<dds_duration_t>(d.count());
}

}  // namespace sage::transport
