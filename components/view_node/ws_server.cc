// Compiled as C++17 (see ws_server.h): include nothing of the project but ws_server.h.
#define ASIO_STANDALONE
#include "components/view_node/ws_server.h"

#include <atomic>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace sage::view {

using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

struct WsServer::Impl {
  Options options;
  Handlers handlers;
  Server server;
  std::thread thread;
  std::mutex mu;  // the connection tables
  std::map<uint64_t, Hdl> by_id;
  std::map<Hdl, uint64_t, std::owner_less<Hdl>> ids;
  uint64_t next_id = 1;
  std::atomic<uint64_t> dropped{0};
  std::atomic<bool> stopped{false};

  uint64_t id_of(Hdl h) {
    std::lock_guard<std::mutex> lk(mu);
    const auto it = ids.find(h);
    return it == ids.end() ? 0 : it->second;
  }
  bool hdl_of(uint64_t id, Hdl& h) {
    std::lock_guard<std::mutex> lk(mu);
    const auto it = by_id.find(id);
    if (it == by_id.end()) return false;
    h = it->second;
    return true;
  }
};

WsServer::WsServer(const Options& o, Handlers h) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = o;
  m.handlers = std::move(h);
  Server& s = m.server;
  s.clear_access_channels(websocketpp::log::alevel::all);
  s.clear_error_channels(websocketpp::log::elevel::all);
  s.init_asio();
  s.set_reuse_addr(true);
  s.set_max_message_size(o.max_incoming_bytes);
  s.set_validate_handler([this](Hdl hdl) {
    auto con = impl_->server.get_con_from_hdl(hdl);
    for (const auto& p : con->get_requested_subprotocols()) {
      if (p == impl_->options.subprotocol) {
        con->select_subprotocol(p);
        return true;
      }
    }
    return impl_->options.subprotocol.empty();
  });
  s.set_open_handler([this](Hdl hdl) {
    uint64_t id = 0;
    {
      std::lock_guard<std::mutex> lk(impl_->mu);
      id = impl_->next_id++;
      impl_->by_id[id] = hdl;
      impl_->ids[hdl] = id;
    }
    if (impl_->handlers.on_open) impl_->handlers.on_open(id);
  });
  s.set_close_handler([this](Hdl hdl) {
    uint64_t id = 0;
    {
      std::lock_guard<std::mutex> lk(impl_->mu);
      const auto it = impl_->ids.find(hdl);
      if (it == impl_->ids.end()) return;
      id = it->second;
      impl_->by_id.erase(id);
      impl_->ids.erase(it);
    }
    if (impl_->handlers.on_close) impl_->handlers.on_close(id);
  });
  s.set_fail_handler([](Hdl) {});
  s.set_message_handler([this](Hdl hdl, Server::message_ptr msg) {
    const uint64_t id = impl_->id_of(hdl);
    if (id == 0 || !impl_->handlers.on_message) return;
    impl_->handlers.on_message(id, msg->get_opcode() == websocketpp::frame::opcode::binary,
                               msg->get_payload());
  });
  s.set_http_handler([this](Hdl hdl) {
    auto con = impl_->server.get_con_from_hdl(hdl);
    std::string body, type;
    std::string path = con->get_resource();
    const auto q = path.find('?');
    if (q != std::string::npos) path = path.substr(0, q);
    if (impl_->handlers.on_http && impl_->handlers.on_http(path, body, type)) {
      con->set_status(websocketpp::http::status_code::ok);
      con->replace_header("Content-Type", type);
      con->replace_header("Cache-Control", "no-store");
      con->set_body(body);
    } else {
      con->set_status(websocketpp::http::status_code::not_found);
      con->set_body("not found\n");
    }
  });
  websocketpp::lib::error_code ec;
  const auto address = asio::ip::make_address(o.bind, ec);
  if (ec) throw std::runtime_error("sage-view: bad address '" + o.bind + "': " + ec.message());
  s.listen(asio::ip::tcp::endpoint(address, o.port), ec);
  if (ec) {
    throw std::runtime_error("sage-view: cannot listen on " + o.bind + ":" +
                             std::to_string(o.port) + ": " + ec.message());
  }
  s.start_accept(ec);
  if (ec) throw std::runtime_error("sage-view: cannot accept: " + ec.message());
}

WsServer::~WsServer() { stop(); }

uint16_t WsServer::port() const {
  websocketpp::lib::asio::error_code ec;
  const auto ep = impl_->server.get_local_endpoint(ec);
  return ec ? 0 : ep.port();
}

void WsServer::start() {
  impl_->thread = std::thread([this] { impl_->server.run(); });
}

void WsServer::stop() {
  if (impl_->stopped.exchange(true)) return;
  asio::post(impl_->server.get_io_service(), [this] {
    websocketpp::lib::error_code ec;
    impl_->server.stop_listening(ec);
    std::map<uint64_t, Hdl> all;
    {
      std::lock_guard<std::mutex> lk(impl_->mu);
      all = impl_->by_id;
    }
    for (auto& [id, h] : all)
      impl_->server.close(h, websocketpp::close::status::going_away, "bye", ec);
    impl_->server.stop();
  });
  if (impl_->thread.joinable()) impl_->thread.join();
}

void WsServer::send_text(uint64_t connection, std::string text) {
  asio::post(impl_->server.get_io_service(), [this, connection, t = std::move(text)] {
    Hdl h;
    if (!impl_->hdl_of(connection, h)) return;
    websocketpp::lib::error_code ec;
    impl_->server.send(h, t, websocketpp::frame::opcode::text, ec);
  });
}

void WsServer::send_binary(uint64_t connection, std::string data) {
  asio::post(impl_->server.get_io_service(), [this, connection, d = std::move(data)] {
    Hdl h;
    if (!impl_->hdl_of(connection, h)) return;
    websocketpp::lib::error_code ec;
    auto con = impl_->server.get_con_from_hdl(h, ec);
    if (ec) return;
    if (con->get_buffered_amount() > impl_->options.max_buffered_bytes) {
      ++impl_->dropped;
      return;
    }
    impl_->server.send(h, d, websocketpp::frame::opcode::binary, ec);
  });
}

void WsServer::close(uint64_t connection, const std::string& reason) {
  asio::post(impl_->server.get_io_service(), [this, connection, reason] {
    Hdl h;
    if (!impl_->hdl_of(connection, h)) return;
    websocketpp::lib::error_code ec;
    impl_->server.close(h, websocketpp::close::status::policy_violation, reason, ec);
  });
}

uint64_t WsServer::dropped_frames() const { return impl_->dropped.load(); }

}  // namespace sage::view
