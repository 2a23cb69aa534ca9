#pragma once
// The HTTP/1.1 front end (Boost.Beast), plain or over TLS. Only the sources of http/ include
// Beast and Asio: this header is plain C++ so the rest of the daemon compiles quickly.

#include <cstdint>
#include <memory>
#include <string>

#include "api/services.hpp"

namespace demlab::server::http {

struct HttpOptions {
    std::string address = "127.0.0.1";
    std::uint16_t port = 8080;  ///< 0 picks a free port (see port())
    int io_threads = 2;         ///< Asio threads (socket I/O only)
    int handler_threads = 16;   ///< threads that run the router (may block on commits)
    std::size_t max_body_bytes = 32u << 20;
    std::size_t max_header_bytes = 16u << 10;
    /// Every request (head + body), the first on a connection or a later one, must arrive within
    /// this once its first byte has.
    int read_timeout_ms = 10000;
    int idle_timeout_ms = 60000;  ///< keep-alive connections idle longer are closed
    int write_timeout_ms = 30000;
    int max_connections = 1024;
    /// One client address may hold at most this many connections, so that it cannot lock the
    /// others out (its further connections get 503).
    int max_connections_per_address = 64;
    /// Request bodies being received at once, in bytes (Content-Length, or max_body_bytes for a
    /// chunked body, reserved when the head has arrived): beyond it a request gets 503.
    std::size_t max_body_bytes_in_flight = 128u << 20;
    /// PEM files of the certificate (chain, leaf first) and its unencrypted private key. With
    /// both, the listener speaks only HTTPS (TLS 1.2 or later), and a connection's handshake
    /// must end within read_timeout_ms.
    std::string tls_cert_file;
    std::string tls_key_file;
    bool tls() const { return !tls_cert_file.empty() || !tls_key_file.empty(); }
};

/// Why the TLS files of `options` cannot serve (one of the two missing, unreadable, not PEM, a
/// key that is not the certificate's), or "" when they can or TLS is off. demlabd asks before
/// it starts anything, so that a bad file is a configuration error and not a failed listen.
std::string tls_problem(const HttpOptions& options);

class HttpServer {
  public:
    HttpServer(HttpOptions options, api::Services& services);
    ~HttpServer();
    /// Binds and starts the I/O and handler threads; returns once listening.
    void start();
    /// The bound port (useful with port 0).
    std::uint16_t port() const;
    /// Stops accepting, closes connections and joins every thread.
    void stop();

  private:
    struct impl;
    std::unique_ptr<impl> impl_;
};

}  // namespace demlab::server::http
