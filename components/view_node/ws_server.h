// A WebSocket + HTTP server on one port (websocketpp over standalone asio, Debian's
// libwebsocketpp-dev and libasio-dev), behind an interface free of both: ws_server.cc is the
// only file that includes them, compiled as C++17 (websocketpp 0.8 does not build as C++20).
// Connections must ask for `subprotocol` (Foxglove's "foxglove.websocket.v1"); others are
// refused. Handlers run on the server's thread; the send functions may be called from any.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace sage::view {

class WsServer {
 public:
  struct Handlers {
    std::function<void(uint64_t connection)> on_open;
    std::function<void(uint64_t connection)> on_close;
    std::function<void(uint64_t connection, bool binary, const std::string& payload)> on_message;
    // GET of a path that is not a WebSocket upgrade: fill body and content type, or false
    // for a 404.
    std::function<bool(const std::string& path, std::string& body, std::string& content_type)>
        on_http;
  };
  struct Options {
    std::string bind = "127.0.0.1";
    uint16_t port = 8765;  // 0: any free port (port() tells which)
    std::string subprotocol;
    size_t max_incoming_bytes = 1u << 20;   // a larger client frame closes the connection
    size_t max_buffered_bytes = 16u << 20;  // a slower reader's frames are dropped beyond this
  };
  // Binds and listens (throws std::runtime_error naming the address when it cannot).
  WsServer(const Options& o, Handlers h);
  ~WsServer();  // stops and joins
  WsServer(const WsServer&) = delete;
  WsServer& operator=(const WsServer&) = delete;

  uint16_t port() const;
  void start();  // runs the server on its own thread
  void stop();

  // Queued for sending; a binary frame for a connection that already has max_buffered_bytes
  // queued is dropped (counted: dropped_frames()).
  void send_text(uint64_t connection, std::string text);
  void send_binary(uint64_t connection, std::string data);
  void close(uint64_t connection, const std::string& reason);
  uint64_t dropped_frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sage::view
