#pragma once
// A small synchronous HTTP/1.1 client for the demlab CLI (Beast lives only in the .cpp).

#include <functional>
#include <map>
#include <stdexcept>
#include <string>

namespace demlab::client {

/// Connection-level failure (DNS, refused, reset, timeout): CLI exit code 3.
class ConnectionError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

struct HttpResult {
    int status = 0;
    std::map<std::string, std::string> headers;  ///< lower-case names
    std::string body;
    std::string header(const std::string& lower_name) const;
};

struct SseEvent {
    std::string id, type, data;
};

class HttpClient {
  public:
    /// `base_url` like "http://127.0.0.1:8080" or "https://lab.example:443"; `token` may be empty
    /// (quickstart mode). For https, `ca_file` (PEM; else $DEMLAB_CACERT) replaces the system's CA
    /// store.
    HttpClient(const std::string& base_url, std::string token, int timeout_ms = 30000,
               std::string ca_file = {});

    HttpResult request(const std::string& method, const std::string& target,
                       const std::string& body = {},
                       const std::map<std::string, std::string>& headers = {});

    /// Streams GET `target` as server-sent events; `on_event` returns false to stop. Returns
    /// when the server closes the stream. Throws ConnectionError on transport failure.
    void stream_events(const std::string& target, const std::string& last_event_id,
                       const std::function<bool(const SseEvent&)>& on_event);

    const std::string& base_url() const { return base_; }

  private:
    std::string base_, host_, port_, token_, ca_file_;
    bool tls_ = false;
    int timeout_ms_;
};

}  // namespace demlab::client
