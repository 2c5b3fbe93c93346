// rosbag2 bags (sqlite3 storage, CDR messages) written by tools/euroc_to_rosbag2.py from the
// simulated EuRoC sequence of the bag tests: the frames equal the folder's (raw mono8 and rgb8
// images little endian, PNG CompressedImage big endian); damaged or unsupported bags are refused
// with the reason; a damaged message is skipped with a warning and the rest is read.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "bag_sequence_fixture.h"
#include "core/error.h"
#include "io/rosbag2/sqlite_bag.h"
#include "pipeline/bag_frame_source.h"
#include "support/bag_writer.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {
namespace fs = std::filesystem;

class Rosbag2Source : public test::BagSequenceFixture {
 protected:
  static fs::path Bag2(const std::string& name) { return Bag(name).replace_extension(".rosbag2"); }
};

TEST_F(Rosbag2Source, FramesEqualTheFoldersForRawAndCompressedImagesInBothByteOrders) {
  for (const auto& [enc, args] : std::vector<std::pair<std::string, std::string>>{
           {"mono8", ""}, {"rgb8", ""}, {"png", "--big-endian"}}) {
    SCOPED_TRACE(enc + " " + args);
    const fs::path dir = Bag2(enc + args);
    DKVINS_WRITE_ROSBAG2_OR_SKIP(Seq(), dir, enc, args);
    EXPECT_TRUE(io::IsRosbag2Path(dir.string()));
    EurocFrameSource folder(Seq().string());
    BagFrameSource bag(dir.string(), WithCalib());
    ExpectSameFrames(folder, bag);
  }
}

TEST_F(Rosbag2Source, TheDb3FileAloneIsABagToo) {
  const fs::path dir = Bag2("png");
  DKVINS_WRITE_ROSBAG2_OR_SKIP(Seq(), dir, "png");
  fs::path db3;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".db3") db3 = e.path();
  const auto bag = io::Rosbag2Reader::Open(db3.string());
  EXPECT_EQ(bag->Topics().size(), 3u);
  EurocFrameSource folder(Seq().string());
  BagFrameSource source(db3.string(), WithCalib());
  EXPECT_EQ(source.size(), folder.size());
}

TEST_F(Rosbag2Source, DamagedAndUnsupportedBagsAreRefusedWithTheReason) {
  const fs::path dir = Bag2("png");
  DKVINS_WRITE_ROSBAG2_OR_SKIP(Seq(), dir, "png");
  const fs::path scratch = test::ScratchDir();
  auto open_error = [](const fs::path& p) {
    return test::ErrorOf<DataError>([&] { io::Rosbag2Reader::Open(p.string()); });
  };
  test::WriteFile(scratch / "garbage.db3", std::string(4096, 'x'));
  EXPECT_NE(open_error(scratch / "garbage.db3").find("file is not a database"), std::string::npos)
      << open_error(scratch / "garbage.db3");
  test::WriteFile(scratch / "empty.db3", "");
  EXPECT_NE(open_error(scratch / "empty.db3").find("not a rosbag2 database (no readable topics table)"),
            std::string::npos);
  fs::path db3;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".db3") db3 = e.path();
  {  // the first quarter of the database: the tables' pages are cut off
    std::ifstream in(db3, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    test::WriteFile(scratch / "truncated.db3", bytes.substr(0, bytes.size() / 4));
  }
  const std::string truncated = open_error(scratch / "truncated.db3");
  EXPECT_NE(truncated.find("truncated.db3: "), std::string::npos) << truncated;
  EXPECT_NE(truncated.find("malformed"), std::string::npos) << truncated;
  fs::create_directories(scratch / "mcap");
  test::WriteFile(scratch / "mcap" / "bag_0.mcap", "");
  EXPECT_NE(open_error(scratch / "mcap").find("MCAP storage (.mcap) not supported"), std::string::npos);
  fs::create_directories(scratch / "zstd");
  test::WriteFile(scratch / "zstd" / "metadata.yaml",
                  "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  compression_format: zstd\n");
  EXPECT_NE(open_error(scratch / "zstd").find("compressed bag (zstd) not supported"), std::string::npos);
  fs::create_directories(scratch / "split");
  fs::copy_file(db3, scratch / "split" / "a_0.db3");
  fs::copy_file(db3, scratch / "split" / "a_1.db3");
  EXPECT_NE(open_error(scratch / "split").find("split bag (2 .db3 files) not supported"), std::string::npos);
}

TEST_F(Rosbag2Source, DamagedMessageIsSkippedAndTheRestRead) {
  const fs::path dir = Bag2("png");
  DKVINS_WRITE_ROSBAG2_OR_SKIP(Seq(), dir, "png");
  const fs::path copy = test::ScratchDir() / "cut";
  fs::create_directories(copy);
  for (const auto& e : fs::directory_iterator(dir)) fs::copy_file(e.path(), copy / e.path().filename());
  // The 10th cam0 image loses all but its first 10 bytes.
  const std::string cmd = "/usr/bin/python3 -c \"import glob, sqlite3; db = sqlite3.connect(glob.glob('" +
                          copy.string() + "/*.db3')[0]); db.execute('UPDATE messages SET data = substr(data, 1, 10) "
                          "WHERE id = (SELECT id FROM messages WHERE topic_id = 1 ORDER BY timestamp LIMIT 1 OFFSET 9)'); "
                          "db.commit()\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EurocFrameSource folder(Seq().string());
  BagFrameSource bag(copy.string(), WithCalib());
  FrameInput f;
  int frames = 0;
  while (bag.Next(&f)) ++frames;
  EXPECT_EQ(frames, folder.size() - 1);
}

}  // namespace
}  // namespace dkvins::pipeline
