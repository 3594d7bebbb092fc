#include "core/transport.h"

#include <gtest/gtest.h>

namespace trigait::core {
namespace {

TEST(EndpointTest, ParsesHostAndPort) {
  const auto e = Endpoint::Parse("127.0.0.1:9000");
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->host, "127.0.0.1");
  EXPECT_EQ(e->port, 9000);
  // Host names (netsim) and the port range's ends.
  EXPECT_EQ(Endpoint::Parse("k1:1"), (Endpoint{"k1", 1}));
  EXPECT_EQ(Endpoint::Parse("server:65535"), (Endpoint{"server", 65535}));
  // The port follows the last colon.
  EXPECT_EQ(Endpoint::Parse("a:b:7"), (Endpoint{"a:b", 7}));
}

TEST(EndpointTest, RejectsMalformed) {
  for (const char* text : {"", "127.0.0.1", ":9000", "host:", "host:0", "host:65536", "host:-1",
                           "host:12a", "host: 12", "host:99999999999"}) {
    EXPECT_FALSE(Endpoint::Parse(text).has_value()) << text;
  }
}

TEST(EndpointTest, PortZeroOnlyWhenAnyPortIsAllowed) {
  EXPECT_EQ(Endpoint::Parse("127.0.0.1:0", /*allow_any_port=*/true), (Endpoint{"127.0.0.1", 0}));
  EXPECT_FALSE(Endpoint::Parse("127.0.0.1:0").has_value());
  EXPECT_FALSE(Endpoint::Parse("127.0.0.1:65536", true).has_value());
}

TEST(EndpointTest, ToStringRoundTripsAndOrders) {
  const Endpoint e{"10.0.0.2", 5555};
  EXPECT_EQ(e.ToString(), "10.0.0.2:5555");
  EXPECT_EQ(Endpoint::Parse(e.ToString()), e);
  EXPECT_LT((Endpoint{"a", 2}), (Endpoint{"b", 1}));
  EXPECT_LT((Endpoint{"a", 1}), (Endpoint{"a", 2}));
}

}  // namespace
}  // namespace trigait::core
