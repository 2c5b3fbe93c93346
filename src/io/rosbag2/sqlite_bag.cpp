#include "io/rosbag2/sqlite_bag.h"

#include <algorithm>
#include <filesystem>
#include <limits>

#include <fmt/format.h>
#include <sqlite3.h>
#include <yaml-cpp/yaml.h>

#include "core/error.h"

namespace dkvins::io {
namespace {
namespace fs = std::filesystem;

std::vector<fs::path> FilesWithExtension(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec) && it->path().extension() == ext) out.push_back(it->path());
  std::sort(out.begin(), out.end());
  return out;
}

// The checks metadata.yaml allows before the database is opened: storage and compression.
void CheckMetadata(const fs::path& yaml_path) {
  YAML::Node info;
  try {
    info = YAML::LoadFile(yaml_path.string())["rosbag2_bagfile_information"];
  } catch (const YAML::Exception& e) {
    throw DataError(yaml_path.string() + ": not a rosbag2 metadata file: " + e.what());
  }
  if (!info) throw DataError(yaml_path.string() + ": no rosbag2_bagfile_information (not a rosbag2 metadata file)");
  const std::string storage = info["storage_identifier"] ? info["storage_identifier"].as<std::string>("") : "sqlite3";
  if (storage != "sqlite3")
    throw DataError(yaml_path.string() + ": storage '" + storage + "' not supported (sqlite3 only; MCAP is not read)");
  const std::string compression = info["compression_format"] ? info["compression_format"].as<std::string>("") : "";
  if (!compression.empty())
    throw DataError(yaml_path.string() + ": compressed bag (" + compression + ") not supported: decompress it with "
                    "`ros2 bag reindex`/`ros2 bag convert` first");
}

fs::path ResolveDatabase(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return p;
  if (!fs::is_directory(p, ec)) throw DataError(path + ": rosbag2 bag not found");
  if (fs::exists(p / "metadata.yaml", ec)) CheckMetadata(p / "metadata.yaml");
  const auto db3 = FilesWithExtension(p, ".db3");
  if (db3.empty()) {
    const bool mcap = !FilesWithExtension(p, ".mcap").empty();
    throw DataError(path + (mcap ? ": MCAP storage (.mcap) not supported (sqlite3 .db3 only)"
                                 : ": no .db3 file in the rosbag2 folder"));
  }
  if (db3.size() > 1)
    throw DataError(fmt::format("{}: split bag ({} .db3 files) not supported; merge it into one", path, db3.size()));
  return db3[0];
}

}  // namespace

bool IsRosbag2Path(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return p.extension() == ".db3";
  if (!fs::is_directory(p, ec)) return p.extension() == ".db3";
  return fs::exists(p / "metadata.yaml", ec) || !FilesWithExtension(p, ".db3").empty();
}

std::unique_ptr<Rosbag2Reader> Rosbag2Reader::Open(const std::string& path) {
  std::unique_ptr<Rosbag2Reader> b(new Rosbag2Reader());
  b->path_ = path;
  b->db_path_ = ResolveDatabase(path).string();
  std::error_code ec;
  b->file_size_ = fs::file_size(b->db_path_, ec);
  if (sqlite3_open_v2(b->db_path_.c_str(), &b->db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    b->Fail("cannot open the sqlite3 database");
  b->LoadTopics();
  b->LoadIndex();
  if (sqlite3_prepare_v2(b->db_, "SELECT data FROM messages WHERE id = ?", -1, &b->read_, nullptr) != SQLITE_OK)
    b->Fail("cannot prepare the message query");
  return b;
}

Rosbag2Reader::~Rosbag2Reader() {
  sqlite3_finalize(read_);
  sqlite3_close(db_);
}

void Rosbag2Reader::Fail(const std::string& what) const {
  throw DataError(fmt::format("{}: {}: {}", db_path_, what, db_ ? sqlite3_errmsg(db_) : "out of memory"));
}

void Rosbag2Reader::LoadTopics() {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT id, name, type, serialization_format FROM topics ORDER BY id", -1, &st,
                         nullptr) != SQLITE_OK)
    Fail("not a rosbag2 database (no readable topics table)");
  int rc = 0;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    BagConnection c;
    const int64_t id = sqlite3_column_int64(st, 0);
    auto text = [st](int col) {
      const unsigned char* t = sqlite3_column_text(st, col);
      return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
    };
    if (id < 0 || id > std::numeric_limits<uint32_t>::max()) {
      sqlite3_finalize(st);
      throw DataError(fmt::format("{}: topic id {} out of range", db_path_, id));
    }
    c.id = static_cast<uint32_t>(id);
    c.topic = text(1);
    c.type = text(2);
    const std::string format = text(3);
    if (format != "cdr") c.type += " (" + format + " serialization)";  // not decodable
    connections_.push_back(c);
  }
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) Fail("reading the topics table failed");
}

void Rosbag2Reader::LoadIndex() {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT id, topic_id, timestamp FROM messages ORDER BY timestamp, id", -1, &st,
                         nullptr) != SQLITE_OK)
    Fail("not a rosbag2 database (no readable messages table)");
  int rc = 0;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    if (rows_.size() >= std::numeric_limits<uint32_t>::max()) break;
    BagMessageRef ref;
    ref.time = sqlite3_column_int64(st, 2);
    const int64_t topic = sqlite3_column_int64(st, 1);
    if (!Connection(static_cast<uint32_t>(topic)) || topic < 0) continue;  // a message of no listed topic
    ref.connection = static_cast<uint32_t>(topic);
    ref.offset = static_cast<uint32_t>(rows_.size());
    rows_.push_back(sqlite3_column_int64(st, 0));
    index_.push_back(ref);
  }
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE && rc != SQLITE_ROW) Fail("reading the messages table failed");
}

bool Rosbag2Reader::Read(const BagMessageRef& ref, BagMessage* out, std::string* error) {
  if (ref.offset >= rows_.size()) {
    *error = fmt::format("{}: message {} is not in the index", db_path_, ref.offset);
    return false;
  }
  sqlite3_reset(read_);
  sqlite3_bind_int64(read_, 1, rows_[ref.offset]);
  const int rc = sqlite3_step(read_);
  if (rc != SQLITE_ROW) {
    *error = fmt::format("{}: message id {}: {}", db_path_, rows_[ref.offset],
                         rc == SQLITE_DONE ? "not found" : sqlite3_errmsg(db_));
    return false;
  }
  const auto* bytes = static_cast<const uint8_t*>(sqlite3_column_blob(read_, 0));
  const int n = sqlite3_column_bytes(read_, 0);
  out->time = ref.time;
  out->connection = Connection(ref.connection);
  out->data.assign(bytes, bytes + std::max(n, 0));
  return true;
}

}  // namespace dkvins::io
