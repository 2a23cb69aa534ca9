#include "http/session.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <memory>
#include <optional>
#include <type_traits>

#include "api/problem.hpp"
#include "api/router.hpp"
#include "api/sse.hpp"
#include "common/log.hpp"
#include "spec/codes.hpp"

namespace demlab::server::http {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
using tcp = asio::ip::tcp;
using TlsStream = beast::ssl_stream<beast::tcp_stream>;

namespace {

// The status line, Server and the response's headers of a reply written without Beast's
// serializer (streams: SSE, files); the caller ends the head.
std::string raw_head(const api::Response& r) {
    std::string head = "HTTP/1.1 ";
    head += std::to_string(r.status);
    head += ' ';
    head +=
        std::string(bhttp::obsolete_reason(bhttp::int_to_status(static_cast<unsigned>(r.status))));
    head += "\r\nServer: demlabd\r\n";
    for (const auto& [k, v] : r.headers) head += k + ": " + v + "\r\n";
    return head;
}

/// `Stream` is beast::tcp_stream or TlsStream. Beast's HTTP operations and Asio's writes take
/// either, so only the start (the TLS handshake) and the polite end of a connection differ; the
/// timers, limits and timeouts act on the TCP stream underneath both.
template <class Stream>
class Session : public std::enable_shared_from_this<Session<Stream>> {
    static constexpr bool k_tls = std::is_same_v<Stream, TlsStream>;

  public:
    /// `address` was admitted (Shared::admit) for this session, which leaves it when it ends.
    template <class... StreamArgs>
    Session(Shared& sh, std::string address, StreamArgs&&... stream_args)
        : stream_(std::forward<StreamArgs>(stream_args)...),
          timer_(stream_.get_executor()),
          sh_(sh),
          address_(std::move(address)) {
        ++sh_.connections;
    }
    ~Session() {
        close_file();
        release_body();
        sh_.leave(address_);
        --sh_.connections;
    }

    void start() {
        asio::dispatch(stream_.get_executor(), [self = self()] {
            if constexpr (k_tls) {
                self->handshake();
            } else {
                self->do_read(true);
            }
        });
    }

  private:
    std::shared_ptr<Session> self() { return this->shared_from_this(); }
    beast::tcp_stream& tcp_layer() { return beast::get_lowest_layer(stream_); }

    // A client that connects and never completes its handshake (or sends no ClientHello at all)
    // holds its slot for the read timeout at most, as a silent plain client does.
    void handshake() {
        timed_out_ = false;
        arm_timer(sh_.opt.read_timeout_ms);
        stream_.async_handshake(asio::ssl::stream_base::server, [self =
                                                                     self()](beast::error_code ec) {
            self->timer_.cancel();
            if (!ec && !self->timed_out_) return self->do_read(true);
            // Plain HTTP to this port, a client that refused our
            // certificate, a scanner: no reply is possible.
            log::debug("http.tls_handshake_failed", self->timed_out_ ? "timed out" : ec.message(),
                       {}, {}, {{"remote", self->address_}});
            self->close();
        });
    }

    void do_read(bool first) {
        parser_.emplace();
        parser_->header_limit(static_cast<std::uint32_t>(sh_.opt.max_header_bytes));
        parser_->body_limit(sh_.opt.max_body_bytes);
        timed_out_ = false;
        if (first || buffer_.size() > 0) return read_request();
        // A keep-alive connection waits up to idle_timeout for the next request's first bytes;
        // from there the request has read_timeout, as the first one had (a slow second request
        // held the connection for the whole idle timeout). The wait reads those bytes rather
        // than polling the socket: over TLS they may already be decrypted in the stream.
        arm_timer(sh_.opt.idle_timeout_ms);
        stream_.async_read_some(buffer_.prepare(8192),
                                [self = self()](beast::error_code ec, std::size_t n) {
                                    self->timer_.cancel();
                                    if (ec || self->timed_out_) return self->close();
                                    self->buffer_.commit(n);
                                    self->read_request();
                                });
    }

    void read_request() {
        timed_out_ = false;
        arm_timer(sh_.opt.read_timeout_ms);
        bhttp::async_read_header(
            stream_, buffer_, *parser_,
            [self = self()](beast::error_code ec, std::size_t) { self->on_header(ec); });
    }

    // The head is in: reserve the body's bytes against the daemon's budget, then read it.
    void on_header(beast::error_code ec) {
        if (ec) return on_read(ec);
        std::size_t want = 0;
        if (const auto length = parser_->content_length())
            want = static_cast<std::size_t>(*length);
        else if (parser_->chunked())
            want = sh_.opt.max_body_bytes;
        want = std::min(want, sh_.opt.max_body_bytes);  // larger ones fail with 413 below
        if (want > 0 && !sh_.reserve_body(want)) {
            timer_.cancel();
            auto r = api::problem(503, spec::codes::too_many_connections, "Too many request bodies",
                                  "request bodies being received exceed the daemon's budget of " +
                                      std::to_string(sh_.opt.max_body_bytes_in_flight) +
                                      " bytes; retry shortly");
            r.set("Retry-After", "1");
            return reply_and_close(std::move(r));
        }
        reserved_ = want;
        bhttp::async_read(
            stream_, buffer_, *parser_,
            [self = self()](beast::error_code ec, std::size_t) { self->on_read(ec); });
    }

    void release_body() {
        if (reserved_ == 0) return;
        sh_.body_bytes -= reserved_;
        reserved_ = 0;
    }

    void arm_timer(int ms) {
        timer_.expires_after(std::chrono::milliseconds(ms));
        timer_.async_wait([self = self()](beast::error_code ec) {
            if (ec) return;
            self->timed_out_ = true;
            beast::error_code ignored;
            self->tcp_layer().socket().cancel(ignored);
        });
    }

    void on_read(beast::error_code ec) {
        timer_.cancel();
        // The client went away (over TLS, possibly without its close_notify).
        if (ec == bhttp::error::end_of_stream || ec == asio::error::connection_reset ||
            ec == asio::ssl::error::stream_truncated) {
            return close();
        }
        if (timed_out_) {
            // Nothing received at all on an idle keep-alive connection: just close it.
            if (buffer_.size() == 0 && !parser_->got_some()) return close();
            return reply_and_close(
                api::problem(408, spec::codes::request_timeout, "Request timeout",
                             "the request did not arrive completely within " +
                                 std::to_string(sh_.opt.read_timeout_ms) + " ms"));
        }
        if (ec == bhttp::error::body_limit) {
            return reply_and_close(
                api::problem(413, spec::codes::body_too_large, "Request body too large",
                             "the body exceeds the limit of " +
                                 std::to_string(sh_.opt.max_body_bytes) + " bytes",
                             {{"limit", sh_.opt.max_body_bytes}}));
        }
        if (ec == bhttp::error::header_limit) {
            return reply_and_close(
                api::problem(431, spec::codes::header_too_large, "Request header too large",
                             "the header exceeds the limit of " +
                                 std::to_string(sh_.opt.max_header_bytes) + " bytes"));
        }
        if (ec) {
            if (ec == asio::error::operation_aborted || ec == asio::error::eof) return close();
            return reply_and_close(api::problem(400, spec::codes::malformed_http,
                                                "Malformed HTTP request",
                                                "the request could not be parsed as HTTP/1.1"));
        }
        auto msg = parser_->release();
        keep_alive_ = msg.keep_alive();
        auto req = std::make_shared<api::Request>();
        req->method = std::string(msg.method_string());
        req->target = std::string(msg.target());
        for (const auto& f : msg)
            req->headers[std::string(f.name_string())] = std::string(f.value());
        req->body = std::move(msg.body());
        beast::error_code ep_ec;
        auto ep = tcp_layer().socket().remote_endpoint(ep_ec);
        if (!ep_ec) req->remote = ep.address().to_string();
        head_only_ = req->method == "HEAD";
        // The router may block (it waits for group commits), so it runs on the handler pool.
        // The body's reservation ends with the request, when the router is done with it.
        asio::post(*sh_.handlers, [self = self(), req]() mutable {
            auto resp = std::make_shared<api::Response>(api::route(*req, self->sh_.svc));
            req.reset();
            // Counted before the pool's join can return: a stop waits for this reply's write.
            auto unsent = std::make_shared<Shared::UnsentReply>(self->sh_);
            asio::post(self->stream_.get_executor(), [self, resp, unsent] {
                self->release_body();
                self->write(resp, unsent);
            });
        });
    }

    /// `unsent` (may be null) is released when the reply's head and body are written; for a
    /// file or an event stream, when its head is.
    void write(std::shared_ptr<api::Response> r, std::shared_ptr<Shared::UnsentReply> unsent = {}) {
        if (r->sse) return start_sse(r, std::move(unsent));
        if (r->file) return start_file(r, std::move(unsent));
        auto res = std::make_shared<bhttp::response<bhttp::string_body>>();
        res->version(11);
        res->result(static_cast<unsigned>(r->status));
        res->set(bhttp::field::server, "demlabd");
        for (const auto& [k, v] : r->headers) res->set(k, v);
        bool keep = keep_alive_ && !close_after_ && !sh_.stopping;
        res->keep_alive(keep);
        std::size_t body_size = r->body.size();
        res->body() = std::move(r->body);
        res->prepare_payload();
        if (head_only_) {
            res->body().clear();
            res->content_length(body_size);
        }
        tcp_layer().expires_after(std::chrono::milliseconds(sh_.opt.write_timeout_ms));
        bhttp::async_write(stream_, *res,
                           [self = self(), res, keep, unsent](beast::error_code ec, std::size_t) {
                               self->tcp_layer().expires_never();
                               if (ec || !keep) return self->close_after_write();
                               self->do_read(false);
                           });
    }

    void reply_and_close(api::Response r) {
        close_after_ = true;
        r.route = "rejected";
        sh_.svc.metrics.observe_request("rejected", "?", r.status, 0);
        write(std::make_shared<api::Response>(std::move(r)));
    }

    void close_after_write() {
        if constexpr (k_tls) {
            // First our close_notify, which tells the client that the reply is whole (a client
            // reading to the end, as an event stream's does, otherwise sees a truncation); its
            // own close_notify, or the linger timeout, ends the wait.
            timed_out_ = false;
            arm_timer(k_linger_ms);
            stream_.async_shutdown([self = self()](beast::error_code) {
                self->timer_.cancel();
                self->half_close_and_drain();
            });
        } else {
            half_close_and_drain();
        }
    }

    // Half-close, then discard what the client still sends (briefly), so it reads our reply
    // instead of a connection reset.
    void half_close_and_drain() {
        beast::error_code ec;
        tcp_layer().socket().shutdown(tcp::socket::shutdown_send, ec);
        drain_buf_ = std::make_shared<std::array<char, 8192>>();
        arm_timer(k_linger_ms);
        drain();
    }

    void drain() {
        tcp_layer().socket().async_read_some(asio::buffer(*drain_buf_),
                                             [self = self()](beast::error_code ec, std::size_t) {
                                                 if (ec || self->timed_out_) return self->close();
                                                 self->drain();
                                             });
    }

    void close() {
        timer_.cancel();
        beast::error_code ec;
        tcp_layer().socket().shutdown(tcp::socket::shutdown_both, ec);
        tcp_layer().socket().close(ec);
    }

    // --- file bodies, streamed a chunk at a time ---
    void start_file(std::shared_ptr<api::Response> r, std::shared_ptr<Shared::UnsentReply> unsent) {
        file_ = *r->file;
        file_sent_ = 0;
        file_fd_ = ::open(file_.path.c_str(), O_RDONLY | O_CLOEXEC);
        if (file_fd_ < 0) return close();  // verified a moment ago: gone since, nothing to say
        const bool keep = keep_alive_ && !close_after_ && !sh_.stopping;
        std::string head = raw_head(*r);
        head += "Content-Length: ";
        head += std::to_string(file_.length);
        head += keep ? "\r\nConnection: keep-alive\r\n\r\n" : "\r\nConnection: close\r\n\r\n";
        send_raw(std::move(head), [keep, unsent](Session& s) { s.send_file_chunk(keep); });
    }

    void send_file_chunk(bool keep) {
        constexpr std::uint64_t k_chunk = 256u << 10;
        const std::uint64_t left = head_only_ ? 0 : file_.length - file_sent_;
        if (left == 0) {
            close_file();
            if (!keep) return close_after_write();
            return do_read(false);
        }
        std::string chunk(static_cast<std::size_t>(std::min(left, k_chunk)), '\0');
        const auto n = ::pread(file_fd_, chunk.data(), chunk.size(),
                               static_cast<off_t>(file_.begin + file_sent_));
        if (n <= 0) return close();  // truncated under us: the client sees a short body
        chunk.resize(static_cast<std::size_t>(n));
        file_sent_ += static_cast<std::uint64_t>(n);
        send_raw(std::move(chunk), [keep](Session& s) { s.send_file_chunk(keep); });
    }

    void close_file() {
        if (file_fd_ >= 0) ::close(file_fd_);
        file_fd_ = -1;
    }

    // --- server-sent events ---
    void start_sse(std::shared_ptr<api::Response> r, std::shared_ptr<Shared::UnsentReply> unsent) {
        sse_ = *r->sse;
        std::string head = raw_head(*r);
        head += "Connection: close\r\n\r\n" + api::sse_retry(2000);
        last_sent_ = std::chrono::steady_clock::now();
        send_raw(std::move(head), [unsent](Session& s) { s.sse_poll(); });
    }

    template <class Next>
    void send_raw(std::string data, Next next) {
        auto buf = std::make_shared<std::string>(std::move(data));
        tcp_layer().expires_after(std::chrono::milliseconds(sh_.opt.write_timeout_ms));
        asio::async_write(stream_, asio::buffer(*buf),
                          [self = self(), buf, next](beast::error_code ec, std::size_t) {
                              self->tcp_layer().expires_never();
                              if (ec) return self->close();
                              next(*self);
                          });
    }

    void sse_poll() {
        if (sh_.stopping) return close();
        timer_.expires_after(
            std::chrono::milliseconds(sse_first_ ? 0 : sh_.svc.config.sse_poll_ms));
        sse_first_ = false;
        timer_.async_wait([self = self()](beast::error_code ec) {
            if (ec) return self->close();
            asio::post(*self->sh_.handlers, [self] {
                auto batch = api::next_sse_batch(self->sh_.svc.catalog, self->sse_);
                asio::post(self->stream_.get_executor(), [self, batch = std::move(batch)] {
                    self->sse_deliver(batch.frames, batch.finished);
                });
            });
        });
    }

    void sse_deliver(std::string out, bool finished) {
        auto now = std::chrono::steady_clock::now();
        if (out.empty() &&
            now - last_sent_ >= std::chrono::milliseconds(sh_.svc.config.sse_keepalive_ms)) {
            out = api::sse_keepalive();
        }
        if (out.empty()) return sse_poll();
        last_sent_ = now;
        send_raw(std::move(out), [finished](Session& s) {
            if (finished) return s.close_after_write();
            s.sse_poll();
        });
    }

    /// How long a closing connection waits for the client's last bytes (and, over TLS, first
    /// for its close_notify).
    static constexpr int k_linger_ms = 500;

    Stream stream_;
    asio::steady_timer timer_;
    Shared& sh_;
    beast::flat_buffer buffer_;
    std::optional<bhttp::request_parser<bhttp::string_body>> parser_;
    bool timed_out_ = false;
    bool keep_alive_ = false;
    bool close_after_ = false;
    bool head_only_ = false;
    bool sse_first_ = true;
    api::SseStream sse_;
    std::chrono::steady_clock::time_point last_sent_;
    std::shared_ptr<std::array<char, 8192>> drain_buf_;
    std::string address_;
    std::size_t reserved_ = 0;  ///< body bytes this request holds of Shared::body_bytes
    api::FileBody file_;
    std::uint64_t file_sent_ = 0;
    int file_fd_ = -1;
};

}  // namespace

namespace {
// The session owns the address's slot from its construction on (its destructor leaves it); a
// session that cannot be made (SSL_new out of memory) gives the slot back here.
template <class Stream, class... StreamArgs>
void make_and_start(Shared& shared, const std::string& address, StreamArgs&&... args) {
    std::shared_ptr<Session<Stream>> session;
    try {
        session =
            std::make_shared<Session<Stream>>(shared, address, std::forward<StreamArgs>(args)...);
    } catch (...) {
        shared.leave(address);
        throw;
    }
    session->start();
}
}  // namespace

void start_session(tcp::socket socket, Shared& shared, std::string address) {
    make_and_start<beast::tcp_stream>(shared, address, std::move(socket));
}

void start_tls_session(tcp::socket socket, asio::ssl::context& tls, Shared& shared,
                       std::string address) {
    make_and_start<TlsStream>(shared, address, std::move(socket), tls);
}

}  // namespace demlab::server::http
