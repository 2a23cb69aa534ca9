#include "cli/http_client.hpp"

#include <openssl/err.h>
#include <openssl/ssl.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <cstdlib>
#include <optional>

namespace demlab::client {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
using tcp = asio::ip::tcp;

std::string HttpResult::header(const std::string& n) const {
    auto it = headers.find(n);
    return it == headers.end() ? std::string() : it->second;
}

HttpClient::HttpClient(const std::string& base_url, std::string token, int timeout_ms,
                       std::string ca_file)
    : base_(base_url),
      token_(std::move(token)),
      ca_file_(std::move(ca_file)),
      timeout_ms_(timeout_ms) {
    // DEMLAB_CACERT, as DEMLAB_SERVER and DEMLAB_TOKEN: the CLI's --cacert and config set it.
    if (ca_file_.empty() && std::getenv("DEMLAB_CACERT")) ca_file_ = std::getenv("DEMLAB_CACERT");
    std::string rest = base_url;
    if (rest.rfind("http://", 0) == 0) {
        rest = rest.substr(7);
    } else if (rest.rfind("https://", 0) == 0) {
        rest = rest.substr(8);
        tls_ = true;
    } else if (rest.find("://") != std::string::npos) {
        throw ConnectionError("server URLs are http:// or https:// (got '" + base_url + "')");
    }
    while (!rest.empty() && rest.back() == '/') rest.pop_back();
    auto colon = rest.rfind(':');
    if (colon == std::string::npos) {
        host_ = rest;
        port_ = tls_ ? "443" : "80";
    } else {
        host_ = rest.substr(0, colon);
        port_ = rest.substr(colon + 1);
    }
    if (host_.empty()) throw ConnectionError("server URL '" + base_url + "' has no host");
}

namespace {
std::string lower(std::string s) {
    for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

/// One connection to the server, plain or TLS. TLS verifies the server's certificate against the
/// system's store (or `ca_file`, a lab CA) and its name against the URL's host (RFC 2818), and
/// sends the host as SNI: a token never goes to a server that could not prove who it is.
class Connection {
  public:
    Connection(asio::io_context& ioc, bool tls, const std::string& host, const std::string& port,
               const std::string& ca_file, int timeout_ms)
        : plain_(ioc) {
        tcp::resolver resolver(ioc);
        plain_.expires_after(std::chrono::milliseconds(timeout_ms));
        plain_.connect(resolver.resolve(host, port));
        if (!tls) return;
        ctx_.emplace(asio::ssl::context::tls_client);
        ctx_->set_verify_mode(asio::ssl::verify_peer);
        if (ca_file.empty()) {
            ctx_->set_default_verify_paths();
        } else {
            ctx_->load_verify_file(ca_file);
        }
        tls_.emplace(std::move(plain_), *ctx_);
        if (!SSL_set_tlsext_host_name(tls_->native_handle(), host.c_str()))
            throw boost::system::system_error(boost::system::error_code(
                static_cast<int>(::ERR_get_error()), asio::error::get_ssl_category()));
        tls_->set_verify_callback(asio::ssl::host_name_verification(host));
        tls_->handshake(asio::ssl::stream_base::client);
    }
    /// Runs `f` with the stream the bytes go through.
    template <class F>
    decltype(auto) with_stream(F&& f) {
        if (tls_) return f(*tls_);
        return f(plain_);
    }
    void close() {
        beast::error_code ec;
        if (tls_) {
            tls_->shutdown(ec);  // a server that just closes makes this an error: ignored
            beast::get_lowest_layer(*tls_).socket().shutdown(tcp::socket::shutdown_both, ec);
        } else {
            plain_.socket().shutdown(tcp::socket::shutdown_both, ec);
        }
    }
    /// No deadline from here on (an event stream is open-ended).
    void unlimited() {
        if (tls_)
            beast::get_lowest_layer(*tls_).expires_never();
        else
            plain_.expires_never();
    }

  private:
    beast::tcp_stream plain_;
    std::optional<asio::ssl::context> ctx_;
    std::optional<beast::ssl_stream<beast::tcp_stream>> tls_;
};

/// What a TLS failure means to the user (the certificate is the common one).
std::string transport_message(const boost::system::system_error& e) {
    std::string m = e.code().message();
    if (e.code().category() == asio::error::get_ssl_category())
        m += " (TLS: is the server's certificate signed by a CA this machine trusts, or given "
             "with --cacert, and issued for this host name?)";
    return m;
}
}  // namespace

HttpResult HttpClient::request(const std::string& method, const std::string& target,
                               const std::string& body,
                               const std::map<std::string, std::string>& headers) {
    try {
        asio::io_context ioc;
        Connection conn(ioc, tls_, host_, port_, ca_file_, timeout_ms_);
        bhttp::request<bhttp::string_body> req(bhttp::string_to_verb(method), target, 11);
        req.set(bhttp::field::host, host_);
        req.set(bhttp::field::user_agent, "demlab-cli");
        if (!token_.empty()) req.set(bhttp::field::authorization, "Bearer " + token_);
        for (const auto& [k, v] : headers) req.set(k, v);
        if (!body.empty()) {
            if (req.find(bhttp::field::content_type) == req.end()) {
                req.set(bhttp::field::content_type, "application/json");
            }
            req.body() = body;
        }
        req.prepare_payload();
        beast::flat_buffer buf;
        bhttp::response_parser<bhttp::string_body> parser;
        parser.body_limit(std::uint64_t(1) << 34);
        conn.with_stream([&](auto& stream) {
            bhttp::write(stream, req);
            bhttp::read(stream, buf, parser);
        });
        auto res = parser.release();
        HttpResult out;
        out.status = static_cast<int>(res.result_int());
        for (const auto& f : res)
            out.headers[lower(std::string(f.name_string()))] = std::string(f.value());
        out.body = std::move(res.body());
        conn.close();
        return out;
    } catch (const boost::system::system_error& e) {
        throw ConnectionError("cannot reach demlabd at " + base_ + ": " + transport_message(e));
    }
}

void HttpClient::stream_events(const std::string& target, const std::string& last_event_id,
                               const std::function<bool(const SseEvent&)>& on_event) {
    try {
        asio::io_context ioc;
        Connection conn(ioc, tls_, host_, port_, ca_file_, timeout_ms_);
        conn.unlimited();
        std::string req = "GET " + target + " HTTP/1.1\r\nHost: " + host_ +
                          "\r\nAccept: text/event-stream\r\nUser-Agent: demlab-cli\r\n";
        if (!token_.empty()) req += "Authorization: Bearer " + token_ + "\r\n";
        if (!last_event_id.empty()) req += "Last-Event-ID: " + last_event_id + "\r\n";
        req += "\r\n";
        conn.with_stream([&](auto& stream) { asio::write(stream, asio::buffer(req)); });
        std::string buf;
        std::array<char, 8192> chunk{};
        bool head_done = false;
        SseEvent ev;
        for (;;) {
            boost::system::error_code ec;
            std::size_t n = conn.with_stream(
                [&](auto& stream) { return stream.read_some(asio::buffer(chunk), ec); });
            if (n > 0) buf.append(chunk.data(), n);
            if (!head_done) {
                auto end = buf.find("\r\n\r\n");
                if (end != std::string::npos) {
                    std::string status_line = buf.substr(0, buf.find("\r\n"));
                    if (status_line.find(" 200 ") == std::string::npos) {
                        throw std::runtime_error("event stream refused: " + status_line);
                    }
                    buf.erase(0, end + 4);
                    head_done = true;
                }
            }
            if (head_done) {
                std::size_t nl;
                while ((nl = buf.find('\n')) != std::string::npos) {
                    std::string line = buf.substr(0, nl);
                    buf.erase(0, nl + 1);
                    if (!line.empty() && line.back() == '\r') line.pop_back();
                    if (line.empty()) {
                        if (!ev.type.empty() || !ev.data.empty()) {
                            if (!on_event(ev)) return;
                        }
                        ev = SseEvent{};
                        continue;
                    }
                    if (line[0] == ':') continue;  // comment / keep-alive
                    auto colon = line.find(':');
                    std::string field = line.substr(0, colon);
                    std::string value = colon == std::string::npos ? "" : line.substr(colon + 1);
                    if (!value.empty() && value[0] == ' ') value.erase(0, 1);
                    if (field == "id") ev.id = value;
                    if (field == "event") ev.type = value;
                    if (field == "data") ev.data += (ev.data.empty() ? "" : "\n") + value;
                }
            }
            // A TLS server may close without close_notify: that is the end of the stream too.
            if (ec == asio::error::eof || ec == asio::ssl::error::stream_truncated) return;
            if (ec) throw boost::system::system_error(ec);
        }
    } catch (const boost::system::system_error& e) {
        throw ConnectionError("event stream from " + base_ + " failed: " + transport_message(e));
    }
}

}  // namespace demlab::client
