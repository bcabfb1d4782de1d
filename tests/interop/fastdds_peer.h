// What the Fast DDS peers of the interop tests share (fastdds_peer_test.cc,
// lockstep_test.cc): a participant on loopback only, and a type that keeps
// each sample's serialized bytes.
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace selene_test {

// The Fast DDS participant: UDPv4 on loopback only, discovery by unicast.
inline eprosima::fastdds::dds::DomainParticipant* LoopbackParticipant(int domain) {
  eprosima::fastdds::dds::DomainParticipantQos pq;
  pq.name("selene_fastdds_peer");
  pq.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  pq.transport().user_transports.push_back(udp);
  // RTPS well-known ports (spec 9.6.1.1): participants 0..9 of the domain
  for (int id = 0; id < 10; ++id) {
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    peer.port = static_cast<uint32_t>(7400 + 250 * domain + 10 + 2 * id);
    pq.wire_protocol().builtin.initialPeersList.push_back(peer);
  }
  return eprosima::fastdds::dds::DomainParticipantFactory::get_instance()->create_participant(domain, pq);
}

// A type that keeps each sample's serialized bytes (with the 4-byte
// encapsulation header), under a ROS 2 type name: what the peer reads is
// then decoded by the layout of the official .msg files
// (tests/io/ros2_msg_layout.h), not by types generated from Selene's IDL.
class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit RawType(const std::string& name) {
    setName(name.c_str());
    m_typeSize = 64 * 1024;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* v = static_cast<std::vector<uint8_t>*>(data);
    if (v->size() > payload->max_size) return false;
    std::memcpy(payload->data, v->data(), v->size());
    payload->length = static_cast<uint32_t>(v->size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    static_cast<std::vector<uint8_t>*>(data)->assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<std::vector<uint8_t>*>(data)->size()); };
  }
  void* createData() override { return new std::vector<uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<uint8_t>*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

}  // namespace selene_test
