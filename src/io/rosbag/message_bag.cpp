#include "io/rosbag/message_bag.h"

#include <map>

#include "io/rosbag/bag_reader.h"
#include "io/rosbag2/sqlite_bag.h"

namespace dkvins::io {

double BagTopicInfo::RateHz() const {
  if (count < 2 || last <= first) return 0;
  return static_cast<double>(count - 1) / ToSeconds(last - first);
}

const BagConnection* MessageBag::Connection(uint32_t id) const {
  for (const auto& c : connections())
    if (c.id == id) return &c;
  return nullptr;
}

std::vector<BagTopicInfo> MessageBag::Topics() const {
  std::map<std::string, BagTopicInfo> by_topic;
  for (const auto& c : connections()) {
    BagTopicInfo& t = by_topic[c.topic];
    t.topic = c.topic;
    if (t.type.empty()) t.type = c.type;
    else if (t.type != c.type && t.type.find(c.type) == std::string::npos) t.type += ", " + c.type;
  }
  for (const auto& m : index()) {
    BagTopicInfo& t = by_topic[Connection(m.connection)->topic];
    if (t.count == 0 || m.time < t.first) t.first = m.time;
    if (t.count == 0 || m.time > t.last) t.last = m.time;
    ++t.count;
  }
  std::vector<BagTopicInfo> out;
  for (auto& kv : by_topic) out.push_back(std::move(kv.second));
  return out;
}

std::vector<BagMessageRef> MessageBag::Select(const std::set<std::string>& topics) const {
  std::set<uint32_t> ids;
  for (const auto& c : connections())
    if (topics.count(c.topic)) ids.insert(c.id);
  std::vector<BagMessageRef> out;
  for (const auto& m : index())
    if (ids.count(m.connection)) out.push_back(m);
  return out;
}

bool IsMessageBagPath(const std::string& path) { return IsRosbagPath(path) || IsRosbag2Path(path); }

std::unique_ptr<MessageBag> OpenMessageBag(const std::string& path) {
  if (IsRosbag2Path(path)) return Rosbag2Reader::Open(path);
  return BagReader::Open(path);
}

}  // namespace dkvins::io
