#include "http/server.hpp"

#include <fcntl.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <thread>

#include "common/log.hpp"
#include "http/session.hpp"
#include "http/shared.hpp"

namespace demlab::server::http {

namespace asio = boost::asio;
namespace ssl = boost::asio::ssl;
using tcp = asio::ip::tcp;

namespace {

// OpenSSL's reason for a failed call; its error queue is left empty for whatever comes next
// on this thread.
std::string ssl_reason(const boost::system::error_code& ec) {
    std::string why = ec.message();
    ::ERR_clear_error();
    return why;
}

void must_be_readable(const char* option, const std::string& file) {
    // open(2) itself, for an errno that is its own (an ifstream's is not guaranteed to be).
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        ::close(fd);
        return;
    }
    std::string why(option);
    why.append(" ").append(file).append(": ").append(std::strerror(errno));
    throw std::invalid_argument(why);
}

/// The server's TLS settings: TLS 1.2 or later, no compression, no renegotiation, the
/// certificate chain and key of `o`. Throws std::invalid_argument naming the option at fault.
std::unique_ptr<ssl::context> make_tls_context(const HttpOptions& o) {
    if (o.tls_cert_file.empty()) throw std::invalid_argument("--tls-key needs --tls-cert");
    if (o.tls_key_file.empty()) throw std::invalid_argument("--tls-cert needs --tls-key");
    must_be_readable("--tls-cert", o.tls_cert_file);
    must_be_readable("--tls-key", o.tls_key_file);
    auto ctx = std::make_unique<ssl::context>(ssl::context::tls_server);
    ctx->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                     ssl::context::no_sslv3 | ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 |
                     ssl::context::single_dh_use | ssl::context::no_compression);
    SSL_CTX_set_min_proto_version(ctx->native_handle(), TLS1_2_VERSION);
    // A client asking for renegotiation again and again costs the server a handshake each time.
    SSL_CTX_set_options(ctx->native_handle(), SSL_OP_NO_RENEGOTIATION);
    // An encrypted key would make OpenSSL ask for its passphrase on the terminal, which a
    // service does not have: it fails to load instead.
    ctx->set_password_callback(
        [](std::size_t, ssl::context::password_purpose) { return std::string(); });
    boost::system::error_code ec;
    ctx->use_certificate_chain_file(o.tls_cert_file, ec);
    if (ec)
        throw std::invalid_argument("--tls-cert " + o.tls_cert_file + ": " + ssl_reason(ec) +
                                    " (expected PEM: the server's certificate, then any "
                                    "intermediate CA's)");
    ctx->use_private_key_file(o.tls_key_file, ssl::context::pem, ec);
    // OpenSSL finds the mismatch as it loads the key (of the certificate's type) or, for a key
    // of another type, only when asked.
    const auto code = static_cast<unsigned long>(ec.value());
    const bool mismatch =
        ec ? ERR_GET_LIB(code) == ERR_LIB_X509 && ERR_GET_REASON(code) == X509_R_KEY_VALUES_MISMATCH
           : SSL_CTX_check_private_key(ctx->native_handle()) != 1;
    if (mismatch) {
        ::ERR_clear_error();
        throw std::invalid_argument("--tls-key " + o.tls_key_file +
                                    ": not the private key of the certificate in --tls-cert " +
                                    o.tls_cert_file);
    }
    if (ec)
        throw std::invalid_argument("--tls-key " + o.tls_key_file + ": " + ssl_reason(ec) +
                                    " (expected an unencrypted PEM private key)");
    return ctx;
}

}  // namespace

std::string tls_problem(const HttpOptions& options) {
    if (!options.tls()) return {};
    try {
        make_tls_context(options);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return {};
}

struct HttpServer::impl {
    Shared shared;
    /// Set when the listener speaks HTTPS. Declared before the io_context so that it outlives
    /// the sessions the context's handlers still hold when it is destroyed.
    std::unique_ptr<ssl::context> tls;
    asio::io_context ioc;
    /// Keeps the I/O threads running until stop(): once the acceptor is closed, a context whose
    /// sessions all wait on the handler pool has no operation of its own, and run() would
    /// return before the replies that the pool then posts were written.
    std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work;
    /// On a strand of its own: the accept handler re-arms the accept on one I/O thread while
    /// stop()'s close may run on another, and an acceptor is not safe for concurrent use.
    tcp::acceptor acceptor{asio::make_strand(ioc)};
    std::vector<std::thread> threads;
    std::uint16_t port = 0;

    impl(HttpOptions o, api::Services& s) : shared(std::move(o), s) {}

    // Over the connection cap, or over this address's: a short 503 and close, without a
    // session. Over TLS just the close: a reply would first cost a handshake, the work that
    // the cap is there to bound.
    void refuse(tcp::socket sock) {
        static const std::string body =
            "{\"type\":\"urn:demlab:problem:demlab.limits.006\",\"title\":\"Too many "
            "connections\",\"status\":503,\"code\":\"demlab.limits.006\"}";
        static const std::string busy =
            "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/problem+json\r\n"
            "Retry-After: 1\r\nConnection: close\r\nContent-Length: " +
            std::to_string(body.size()) + "\r\n\r\n" + body;
        boost::system::error_code ec;
        if (!tls) asio::write(sock, asio::buffer(busy), ec);
        sock.close(ec);
    }

    void accept() {
        acceptor.async_accept(asio::make_strand(ioc), [this](boost::system::error_code ec,
                                                             tcp::socket sock) {
            if (ec) {
                if (!shared.stopping) accept();
                return;
            }
            boost::system::error_code aec;
            const auto remote = sock.remote_endpoint(aec);
            const std::string address = aec ? std::string("?") : remote.address().to_string();
            if (shared.connections.load() >= shared.opt.max_connections || !shared.admit(address)) {
                refuse(std::move(sock));
            } else {
                // A session that cannot be made has given its slot back; the exception must not
                // leave the accept loop, which would end the daemon.
                try {
                    if (tls)
                        start_tls_session(std::move(sock), *tls, shared, address);
                    else
                        start_session(std::move(sock), shared, address);
                } catch (const std::exception& e) {
                    log::warn("http.session_failed", e.what(), {}, {}, {{"remote", address}});
                }
            }
            accept();
        });
    }
};

HttpServer::HttpServer(HttpOptions options, api::Services& services)
    : impl_(std::make_unique<impl>(std::move(options), services)) {}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
    if (impl_->shared.opt.tls()) impl_->tls = make_tls_context(impl_->shared.opt);
    auto addr = asio::ip::make_address(impl_->shared.opt.address);
    tcp::endpoint ep(addr, impl_->shared.opt.port);
    impl_->acceptor.open(ep.protocol());
    impl_->acceptor.set_option(asio::socket_base::reuse_address(true));
    impl_->acceptor.bind(ep);
    impl_->acceptor.listen(asio::socket_base::max_listen_connections);
    impl_->port = impl_->acceptor.local_endpoint().port();
    impl_->accept();
    impl_->work.emplace(impl_->ioc.get_executor());
    for (int i = 0; i < std::max(1, impl_->shared.opt.io_threads); ++i) {
        impl_->threads.emplace_back([this] { impl_->ioc.run(); });
    }
}

std::uint16_t HttpServer::port() const { return impl_->port; }

void HttpServer::stop() {
    if (!impl_ || impl_->shared.stopping.exchange(true)) return;
    asio::post(impl_->acceptor.get_executor(), [this] {
        boost::system::error_code ec;
        impl_->acceptor.close(ec);
    });
    // The routes in progress finish (their replies are posted to the io_context) and their
    // replies are written, then the I/O threads stop. A session may still post to the handler pool
    // after its join, from an I/O thread, until those threads are joined; that work is never run,
    // and destroying it ends the sessions it holds, whose timers and sockets need their io_context.
    // So the pool goes last of the three and before the io_context (a member declared after
    // Shared).
    impl_->shared.handlers->join();
    // What the routes answered is on its way to the sockets (a token rotation's new token, a
    // cancel's confirmation: changes already committed). Let those writes end, for as long as
    // a write may take and at most 5 s, before the I/O threads stop.
    const auto deadline =
        std::chrono::steady_clock::now() +
        std::chrono::milliseconds(std::min(impl_->shared.opt.write_timeout_ms, 5000));
    while (impl_->shared.replies_unsent.load() > 0 && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    impl_->work.reset();
    impl_->ioc.stop();
    for (auto& t : impl_->threads) {
        if (t.joinable()) t.join();
    }
    impl_->shared.handlers.reset();
}

}  // namespace demlab::server::http
