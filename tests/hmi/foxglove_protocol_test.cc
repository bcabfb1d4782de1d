// A client's messages to the operator-console server, without sockets
// (FoxgloveClientState; the Beast session only feeds it).
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "selene/hmi/foxglove_protocol.h"

namespace selene::hmi {
namespace {

struct Recorder {
  std::vector<std::pair<int, std::string>> statuses;
  std::map<uint32_t, int> subscribed;
  FoxgloveClientState state{
      2, 9, [this](int level, const std::string& m) { statuses.emplace_back(level, m); },
      [this](uint32_t ch, int delta) { subscribed[ch] += delta; }};
};

TEST(FoxgloveClientState, SubscribesAndUnsubscribes) {
  Recorder r;
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":2,"channelId":2}]})");
  EXPECT_TRUE(r.statuses.empty());
  EXPECT_EQ(r.subscribed[1], 1);
  EXPECT_EQ(r.subscribed[2], 1);
  EXPECT_EQ(r.state.SubscriptionsTo(2), std::vector<uint32_t>{2});
  r.state.OnText(R"({"op":"unsubscribe","subscriptionIds":[1]})");
  EXPECT_EQ(r.subscribed[1], 0);
  r.state.UnsubscribeAll();
  EXPECT_EQ(r.subscribed[2], 0);
  EXPECT_TRUE(r.state.subscriptions().empty());
}

TEST(FoxgloveClientState, ReportsBadSubscriptions) {
  Recorder r;
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":3},{"id":4,"channelId":1},)"
                 R"({"id":4,"channelId":2}]})");
  ASSERT_EQ(r.statuses.size(), 2u);
  EXPECT_EQ(r.statuses[0].second, "subscribe: unknown channel 3");
  EXPECT_EQ(r.statuses[1].second, "subscribe: subscription id 4 is in use");
  EXPECT_EQ(r.subscribed[1], 1);
  EXPECT_EQ(r.subscribed[2], 0);
  r.state.OnText(R"({"op":"unsubscribe","subscriptionIds":[7]})");
  EXPECT_EQ(r.statuses.back(), (std::pair<int, std::string>{1, "unsubscribe: no subscription 7"}));
}

// Hundreds of subscriptions (here 300 to one channel): the first 64 are
// taken, the rest refused, each with a status; the state keeps working.
TEST(FoxgloveClientState, HundredsOfSubscriptionsAreCappedAndReported) {
  Recorder r;
  std::string subs;
  for (int k = 1; k <= 300; ++k) subs += (k > 1 ? "," : "") + ("{\"id\":" + std::to_string(k) + ",\"channelId\":1}");
  r.state.OnText(R"({"op":"subscribe","subscriptions":[)" + subs + "]}");
  EXPECT_EQ(r.subscribed[1], static_cast<int>(FoxgloveClientState::kMaxSubscriptions));
  EXPECT_EQ(r.state.SubscriptionsTo(1).size(), FoxgloveClientState::kMaxSubscriptions);
  ASSERT_EQ(r.statuses.size(), 300u - FoxgloveClientState::kMaxSubscriptions);
  EXPECT_EQ(r.statuses.front().second, "subscribe: at most 64 subscriptions per client; subscription id 65 refused");
  r.state.OnText(R"({"op":"unsubscribe","subscriptionIds":[1]})");
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":1000,"channelId":2}]})");
  EXPECT_EQ(r.subscribed[2], 1);
}

TEST(FoxgloveClientState, AdvertisedChannelsCarryClientMessages) {
  Recorder r;
  r.state.OnText(R"({"op":"advertise","channels":[{"id":5,"topic":"/cmd_vel","encoding":"json",)"
                 R"("schemaName":"geometry_msgs/msg/Twist"},{"id":6,"topic":"/x","encoding":"cdr"}]})");
  ASSERT_EQ(r.statuses.size(), 1u);
  EXPECT_EQ(r.statuses[0].second, "advertise: encoding 'cdr' is not supported (json)");
  const std::string frame = std::string("\x01\x05\x00\x00\x00", 5) + R"({"linear":{"x":1}})";
  const auto m = r.state.OnBinary(frame);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->client, 9u);
  EXPECT_EQ(m->topic, "/cmd_vel");
  EXPECT_EQ(m->schema_name, "geometry_msgs/msg/Twist");
  EXPECT_EQ(m->payload, R"({"linear":{"x":1}})");
  r.state.OnText(R"({"op":"unadvertise","channelIds":[5]})");
  EXPECT_FALSE(r.state.OnBinary(frame));
  EXPECT_EQ(r.statuses.back().second, "client message on channel 5, which was not advertised");
  EXPECT_FALSE(r.state.OnBinary("\x02zz"));
}

TEST(FoxgloveClientState, MalformedMessagesAreReportedNotThrown) {
  Recorder r;
  for (const char* text : {"{", "[1,2]", R"({"op":3})", R"({"op":"subscribe"})", R"({"op":"dance"})",
                           R"({"op":"subscribe","subscriptions":[{"id":"one","channelId":1}]})"})
    EXPECT_NO_THROW(r.state.OnText(text)) << text;
  EXPECT_EQ(r.statuses.size(), 6u);
  EXPECT_TRUE(r.state.subscriptions().empty());
}

// Found with the ws_fuzz target (UBSan): an id that is a number but not a uint32
// went through nlohmann's get<uint32_t>(), where 1e20 is undefined
// behaviour (UBSan: outside the range of 'unsigned int'), -1 wrapped to
// 4294967295 and 2.5 became 2.
TEST(FoxgloveClientState, IdsMustBeUnsigned32BitIntegers) {
  Recorder r;
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":1e20,"channelId":1}]})");
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})");
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":2.5}]})");
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})");
  r.state.OnText(R"({"op":"advertise","channels":[{"id":-5,"topic":"/t","encoding":"json"}]})");
  r.state.OnText(R"({"op":"unsubscribe","subscriptionIds":[1e300]})");
  r.state.OnText(R"({"op":"unadvertise","channelIds":[-1]})");
  ASSERT_EQ(r.statuses.size(), 7u);
  EXPECT_EQ(r.statuses[0].second, "subscribe: id must be an integer in [0, 4294967295], got 1e+20");
  EXPECT_EQ(r.statuses[2].second, "subscribe: channelId must be an integer in [0, 4294967295], got 2.5");
  EXPECT_EQ(r.statuses[5].second, "unsubscribe: a subscription id must be an integer in [0, 4294967295], got 1e+300");
  EXPECT_TRUE(r.state.subscriptions().empty());
  EXPECT_TRUE(r.state.client_channels().empty());
  // the largest id is fine
  r.state.OnText(R"({"op":"subscribe","subscriptions":[{"id":4294967295,"channelId":1}]})");
  EXPECT_EQ(r.state.subscriptions().count(4294967295u), 1u);
}

}  // namespace
}  // namespace selene::hmi
