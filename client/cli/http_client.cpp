#include "cli/http_client.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

namespace demlab::client {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
using tcp = asio::ip::tcp;

std::string HttpResult::header(const std::string& n) const {
    auto it = headers.find(n);
    return it == headers.end() ? std::string() : it->second;
}

HttpClient::HttpClient(const std::string& base_url, std::string token, int timeout_ms)
    : base_(base_url), token_(std::move(token)), timeout_ms_(timeout_ms) {
    std::string rest = base_url;
    if (rest.rfind("http://", 0) == 0) {
        rest = rest.substr(7);
    } else if (rest.find("://") != std::string::npos) {
        throw ConnectionError("only http:// server URLs are supported (got '" + base_url + "')");
    }
    while (!rest.empty() && rest.back() == '/') rest.pop_back();
    auto colon = rest.rfind(':');
    if (colon == std::string::npos) {
        host_ = rest;
        port_ = "80";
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
}  // namespace

HttpResult HttpClient::request(const std::string& method, const std::string& target,
                               const std::string& body,
                               const std::map<std::string, std::string>& headers) {
    try {
        asio::io_context ioc;
        tcp::resolver resolver(ioc);
        beast::tcp_stream stream(ioc);
        stream.expires_after(std::chrono::milliseconds(timeout_ms_));
        stream.connect(resolver.resolve(host_, port_));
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
        bhttp::write(stream, req);
        beast::flat_buffer buf;
        bhttp::response_parser<bhttp::string_body> parser;
        parser.body_limit(std::uint64_t(1) << 34);
        bhttp::read(stream, buf, parser);
        auto res = parser.release();
        HttpResult out;
        out.status = static_cast<int>(res.result_int());
        for (const auto& f : res)
            out.headers[lower(std::string(f.name_string()))] = std::string(f.value());
        out.body = std::move(res.body());
        beast::error_code ec;
        stream.socket().shutdown(tcp::socket::shutdown_both, ec);
        return out;
    } catch (const boost::system::system_error& e) {
        throw ConnectionError("cannot reach demlabd at " + base_ + ": " + e.code().message());
    }
}

void HttpClient::stream_events(const std::string& target, const std::string& last_event_id,
                               const std::function<bool(const SseEvent&)>& on_event) {
    try {
        asio::io_context ioc;
        tcp::resolver resolver(ioc);
        tcp::socket sock(ioc);
        asio::connect(sock, resolver.resolve(host_, port_));
        std::string req = "GET " + target + " HTTP/1.1\r\nHost: " + host_ +
                          "\r\nAccept: text/event-stream\r\nUser-Agent: demlab-cli\r\n";
        if (!token_.empty()) req += "Authorization: Bearer " + token_ + "\r\n";
        if (!last_event_id.empty()) req += "Last-Event-ID: " + last_event_id + "\r\n";
        req += "\r\n";
        asio::write(sock, asio::buffer(req));
        std::string buf;
        std::array<char, 8192> chunk{};
        bool head_done = false;
        SseEvent ev;
        for (;;) {
            boost::system::error_code ec;
            std::size_t n = sock.read_some(asio::buffer(chunk), ec);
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
            if (ec == asio::error::eof) return;
            if (ec) throw boost::system::system_error(ec);
        }
    } catch (const boost::system::system_error& e) {
        throw ConnectionError("event stream from " + base_ + " failed: " + e.code().message());
    }
}

}  // namespace demlab::client
