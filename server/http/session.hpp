#pragma once
// One accepted connection's HTTP/1.1 exchange, over plain TCP or over TLS (http/session.cpp).

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl/context.hpp>
#include <string>

#include "http/shared.hpp"

namespace demlab::server::http {

/// Serves the connection `socket` until it ends. `address` was admitted (Shared::admit) for it
/// and is left when it ends.
void start_session(boost::asio::ip::tcp::socket socket, Shared& shared, std::string address);

/// The same over TLS: the handshake (server side, `tls`) comes first and must end within the
/// read timeout; a client that does not speak TLS is closed without a reply.
void start_tls_session(boost::asio::ip::tcp::socket socket, boost::asio::ssl::context& tls,
                       Shared& shared, std::string address);

}  // namespace demlab::server::http
