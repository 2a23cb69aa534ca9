#pragma once
// What the connections of one HttpServer share: its options, the handler pool and the counters
// behind its connection and body limits. Internal to http/ (includes Asio).

#include <algorithm>
#include <atomic>
#include <boost/asio.hpp>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "api/services.hpp"
#include "http/server.hpp"

namespace demlab::server::http {

struct Shared {
    HttpOptions opt;
    api::Services& svc;
    /// Runs the router, which may block. HttpServer::stop() destroys it once the io_context's
    /// threads are joined: work posted to it after its join is never run, and the sessions that
    /// work holds must die while their io_context is still alive.
    std::optional<boost::asio::thread_pool> handlers;
    std::atomic<int> connections{0};
    std::atomic<bool> stopping{false};
    std::atomic<std::size_t> body_bytes{0};  ///< reserved by requests being received
    /// Replies that a route has made and no write has finished with yet (UnsentReply tokens);
    /// stop() lets them reach their sockets before it stops the I/O threads.
    std::atomic<int> replies_unsent{0};
    std::mutex per_address_mu;
    std::unordered_map<std::string, int> per_address;

    /// Counts a connection from `address`; false (nothing counted) at its cap.
    bool admit(const std::string& address) {
        std::lock_guard lk(per_address_mu);
        int& n = per_address[address];
        if (n >= opt.max_connections_per_address) return false;
        ++n;
        return true;
    }
    void leave(const std::string& address) {
        std::lock_guard lk(per_address_mu);
        if (auto it = per_address.find(address); it != per_address.end() && --it->second <= 0)
            per_address.erase(it);
    }
    bool reserve_body(std::size_t bytes) {
        std::size_t now = body_bytes.load();
        do {
            if (now + bytes > opt.max_body_bytes_in_flight) return false;
        } while (!body_bytes.compare_exchange_weak(now, now + bytes));
        return true;
    }
    /// Counts one reply in replies_unsent for as long as it lives: held by the handlers that
    /// carry the reply to its socket, it goes when the write ends, or when those handlers are
    /// destroyed without running.
    struct UnsentReply {
        Shared& sh;
        explicit UnsentReply(Shared& s) : sh(s) { ++sh.replies_unsent; }
        ~UnsentReply() { --sh.replies_unsent; }
        UnsentReply(const UnsentReply&) = delete;
        UnsentReply& operator=(const UnsentReply&) = delete;
    };

    Shared(HttpOptions o, api::Services& s)
        : opt(std::move(o)),
          svc(s),
          handlers(std::in_place, static_cast<std::size_t>(std::max(1, opt.handler_threads))) {}
};

}  // namespace demlab::server::http
