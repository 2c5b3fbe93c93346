// rosbag2 bags with sqlite3 storage, read without ROS: a folder holding one *.db3 (and usually
// metadata.yaml), or the .db3 file itself. The database has a `topics` table (id, name, type,
// serialization_format, ...) and a `messages` table (id, topic_id, timestamp [ns], data). The
// reader loads the index (id, topic, timestamp of every message, ordered by time) and reads each
// message's data by its id when asked, so memory stays the index whatever the size of the bag.
// Only CDR-serialized topics can be decoded (a topic with another serialization keeps its type
// with the format appended, so `--topics` refuses it by name). Refused with a DataError naming
// the path: MCAP storage, compressed bags (metadata.yaml compression_format), split bags (several
// .db3 files), a file that is not an sqlite3 database or lacks the tables, a damaged database.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "io/rosbag/message_bag.h"

struct sqlite3;
struct sqlite3_stmt;

namespace dkvins::io {

// A *.db3 file, or a folder with metadata.yaml or a *.db3 file in it.
bool IsRosbag2Path(const std::string& path);

class Rosbag2Reader : public MessageBag {
 public:
  static std::unique_ptr<Rosbag2Reader> Open(const std::string& path);
  ~Rosbag2Reader() override;

  const std::string& path() const override { return path_; }
  const std::string& database() const { return db_path_; }
  uint64_t file_size() const override { return file_size_; }
  const std::vector<BagConnection>& connections() const override { return connections_; }
  const std::vector<BagMessageRef>& index() const override { return index_; }
  bool Read(const BagMessageRef& ref, BagMessage* out, std::string* error) override;

 private:
  Rosbag2Reader() = default;
  void LoadTopics();
  void LoadIndex();
  [[noreturn]] void Fail(const std::string& what) const;  // DataError with sqlite's message

  std::string path_, db_path_;
  uint64_t file_size_ = 0;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* read_ = nullptr;  // SELECT data FROM messages WHERE id = ?
  std::vector<BagConnection> connections_;
  std::vector<BagMessageRef> index_;
  std::vector<int64_t> rows_;  // message id of index_[i] (BagMessageRef::offset = i)
};

}  // namespace dkvins::io
