#pragma once
/// Boost.Beast and Asio, for the only two translation units that may include them (each costs
/// ~17 s to compile): src/server/beast_server.cpp (the server) and tests/server_client.cpp (the
/// tests' client). The headers and the short names both use, in one place.

#include <boost/asio/connect.hpp>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

namespace boodle::beast_io {
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
}  // namespace boodle::beast_io
