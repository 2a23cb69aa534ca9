#include "http/server.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "api/problem.hpp"
#include "api/router.hpp"
#include "api/sse.hpp"
#include "catalog/types.hpp"
#include "spec/codes.hpp"

namespace demlab::server::http {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
using tcp = asio::ip::tcp;

namespace {

struct Shared {
    HttpOptions opt;
    api::Services& svc;
    asio::thread_pool handlers;
    std::atomic<int> connections{0};
    std::atomic<bool> stopping{false};
    std::atomic<std::size_t> body_bytes{0};  ///< reserved by requests being received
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
    Shared(HttpOptions o, api::Services& s)
        : opt(std::move(o)),
          svc(s),
          handlers(static_cast<std::size_t>(std::max(1, opt.handler_threads))) {}
};

class Session : public std::enable_shared_from_this<Session> {
  public:
    /// `address` was admitted (Shared::admit) for this session, which leaves it when it ends.
    Session(tcp::socket socket, Shared& sh, std::string address)
        : stream_(std::move(socket)),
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
        asio::dispatch(stream_.get_executor(),
                       [self = shared_from_this()] { self->do_read(true); });
    }

  private:
    void do_read(bool first) {
        parser_.emplace();
        parser_->header_limit(static_cast<std::uint32_t>(sh_.opt.max_header_bytes));
        parser_->body_limit(sh_.opt.max_body_bytes);
        timed_out_ = false;
        if (first || buffer_.size() > 0) return read_request();
        // A keep-alive connection waits up to idle_timeout for the next request's first byte;
        // from there the request has read_timeout, as the first one had (a slow second request
        // held the connection for the whole idle timeout).
        arm_timer(sh_.opt.idle_timeout_ms);
        stream_.socket().async_wait(tcp::socket::wait_read,
                                    [self = shared_from_this()](beast::error_code ec) {
                                        self->timer_.cancel();
                                        if (ec || self->timed_out_) return self->close();
                                        self->read_request();
                                    });
    }

    void read_request() {
        timed_out_ = false;
        arm_timer(sh_.opt.read_timeout_ms);
        bhttp::async_read_header(stream_, buffer_, *parser_,
                                 [self = shared_from_this()](beast::error_code ec, std::size_t) {
                                     self->on_header(ec);
                                 });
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
            [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
    }

    void release_body() {
        if (reserved_ == 0) return;
        sh_.body_bytes -= reserved_;
        reserved_ = 0;
    }

    void arm_timer(int ms) {
        timer_.expires_after(std::chrono::milliseconds(ms));
        timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (ec) return;
            self->timed_out_ = true;
            beast::error_code ignored;
            self->stream_.socket().cancel(ignored);
        });
    }

    void on_read(beast::error_code ec) {
        timer_.cancel();
        if (ec == bhttp::error::end_of_stream || ec == asio::error::connection_reset) {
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
        auto ep = stream_.socket().remote_endpoint(ep_ec);
        if (!ep_ec) req->remote = ep.address().to_string();
        head_only_ = req->method == "HEAD";
        // The router may block (it waits for group commits), so it runs on the handler pool.
        // The body's reservation ends with the request, when the router is done with it.
        asio::post(sh_.handlers, [self = shared_from_this(), req]() mutable {
            auto resp = std::make_shared<api::Response>(api::route(*req, self->sh_.svc));
            req.reset();
            asio::post(self->stream_.get_executor(), [self, resp] {
                self->release_body();
                self->write(resp);
            });
        });
    }

    void write(std::shared_ptr<api::Response> r) {
        if (r->sse) return start_sse(r);
        if (r->file) return start_file(r);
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
        stream_.expires_after(std::chrono::milliseconds(sh_.opt.write_timeout_ms));
        bhttp::async_write(
            stream_, *res,
            [self = shared_from_this(), res, keep](beast::error_code ec, std::size_t) {
                self->stream_.expires_never();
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
        // Half-close, then discard what the client still sends (briefly), so it reads our
        // reply instead of a connection reset.
        beast::error_code ec;
        stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
        drain_buf_ = std::make_shared<std::array<char, 8192>>();
        arm_timer(500);
        drain();
    }

    void drain() {
        stream_.socket().async_read_some(
            asio::buffer(*drain_buf_),
            [self = shared_from_this()](beast::error_code ec, std::size_t) {
                if (ec || self->timed_out_) return self->close();
                self->drain();
            });
    }

    void close() {
        timer_.cancel();
        beast::error_code ec;
        stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
        stream_.socket().close(ec);
    }

    // The status line, Server and the response's headers of a reply written without Beast's
    // serializer (streams: SSE, files); the caller ends the head.
    static std::string raw_head(const api::Response& r) {
        std::string head = "HTTP/1.1 ";
        head += std::to_string(r.status);
        head += ' ';
        head += std::string(
            bhttp::obsolete_reason(bhttp::int_to_status(static_cast<unsigned>(r.status))));
        head += "\r\nServer: demlabd\r\n";
        for (const auto& [k, v] : r.headers) head += k + ": " + v + "\r\n";
        return head;
    }

    // --- file bodies, streamed a chunk at a time ---
    void start_file(std::shared_ptr<api::Response> r) {
        file_ = *r->file;
        file_sent_ = 0;
        file_fd_ = ::open(file_.path.c_str(), O_RDONLY | O_CLOEXEC);
        if (file_fd_ < 0) return close();  // verified a moment ago: gone since, nothing to say
        const bool keep = keep_alive_ && !close_after_ && !sh_.stopping;
        std::string head = raw_head(*r);
        head += "Content-Length: ";
        head += std::to_string(file_.length);
        head += keep ? "\r\nConnection: keep-alive\r\n\r\n" : "\r\nConnection: close\r\n\r\n";
        send_raw(std::move(head), [keep](Session& s) { s.send_file_chunk(keep); });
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
    void start_sse(std::shared_ptr<api::Response> r) {
        sse_ = *r->sse;
        std::string head = raw_head(*r);
        head += "Connection: close\r\n\r\n" + api::sse_retry(2000);
        last_sent_ = std::chrono::steady_clock::now();
        send_raw(std::move(head), [](Session& s) { s.sse_poll(); });
    }

    template <class Next>
    void send_raw(std::string data, Next next) {
        auto buf = std::make_shared<std::string>(std::move(data));
        stream_.expires_after(std::chrono::milliseconds(sh_.opt.write_timeout_ms));
        asio::async_write(
            stream_, asio::buffer(*buf),
            [self = shared_from_this(), buf, next](beast::error_code ec, std::size_t) {
                self->stream_.expires_never();
                if (ec) return self->close();
                next(*self);
            });
    }

    void sse_poll() {
        if (sh_.stopping) return close();
        timer_.expires_after(
            std::chrono::milliseconds(sse_first_ ? 0 : sh_.svc.config.sse_poll_ms));
        sse_first_ = false;
        timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (ec) return self->close();
            asio::post(self->sh_.handlers, [self] {
                std::string out;
                bool finished = false;
                try {
                    auto events = self->sh_.svc.catalog.events_after(self->sse_.job_id,
                                                                     self->sse_.last_event_id, 200);
                    for (const auto& e : events) {
                        out += api::sse_frame(e.id, e.type, e.data);
                        self->sse_.last_event_id = e.id;
                        if (e.type == "state") {
                            auto d = nlohmann::json::parse(e.data, nullptr, false);
                            if (d.is_object() && catalog::is_terminal(d.value("state", ""))) {
                                finished = true;
                            }
                        }
                    }
                } catch (const std::exception&) {
                    finished = true;
                }
                asio::post(self->stream_.get_executor(), [self, out = std::move(out), finished] {
                    self->sse_deliver(out, finished);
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
            if (finished) return s.close();
            s.sse_poll();
        });
    }

    beast::tcp_stream stream_;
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

struct HttpServer::impl {
    Shared shared;
    asio::io_context ioc;
    tcp::acceptor acceptor{ioc};
    std::vector<std::thread> threads;
    std::uint16_t port = 0;

    impl(HttpOptions o, api::Services& s) : shared(std::move(o), s) {}

    void accept() {
        acceptor.async_accept(asio::make_strand(ioc), [this](beast::error_code ec,
                                                             tcp::socket sock) {
            if (ec) {
                if (!shared.stopping) accept();
                return;
            }
            beast::error_code aec;
            const auto remote = sock.remote_endpoint(aec);
            const std::string address = aec ? std::string("?") : remote.address().to_string();
            if (shared.connections.load() >= shared.opt.max_connections || !shared.admit(address)) {
                // Over the connection cap, or over this address's: a short 503 and close,
                // without a session.
                static const std::string body =
                    "{\"type\":\"urn:demlab:problem:demlab.limits.006\",\"title\":\"Too many "
                    "connections\",\"status\":503,\"code\":\"demlab.limits.006\"}";
                static const std::string busy =
                    "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/problem+json\r\n"
                    "Retry-After: 1\r\nConnection: close\r\nContent-Length: " +
                    std::to_string(body.size()) + "\r\n\r\n" + body;
                beast::error_code wec;
                asio::write(sock, asio::buffer(busy), wec);
                sock.close(wec);
            } else {
                std::make_shared<Session>(std::move(sock), shared, address)->start();
            }
            accept();
        });
    }
};

HttpServer::HttpServer(HttpOptions options, api::Services& services)
    : impl_(std::make_unique<impl>(std::move(options), services)) {}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
    auto addr = asio::ip::make_address(impl_->shared.opt.address);
    tcp::endpoint ep(addr, impl_->shared.opt.port);
    impl_->acceptor.open(ep.protocol());
    impl_->acceptor.set_option(asio::socket_base::reuse_address(true));
    impl_->acceptor.bind(ep);
    impl_->acceptor.listen(asio::socket_base::max_listen_connections);
    impl_->port = impl_->acceptor.local_endpoint().port();
    impl_->accept();
    for (int i = 0; i < std::max(1, impl_->shared.opt.io_threads); ++i) {
        impl_->threads.emplace_back([this] { impl_->ioc.run(); });
    }
}

std::uint16_t HttpServer::port() const { return impl_->port; }

void HttpServer::stop() {
    if (!impl_ || impl_->shared.stopping.exchange(true)) return;
    asio::post(impl_->ioc, [this] {
        beast::error_code ec;
        impl_->acceptor.close(ec);
    });
    impl_->shared.handlers.join();
    impl_->ioc.stop();
    for (auto& t : impl_->threads) {
        if (t.joinable()) t.join();
    }
}

}  // namespace demlab::server::http
