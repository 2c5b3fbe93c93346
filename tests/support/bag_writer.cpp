#include "support/bag_writer.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "support/test_paths.h"

namespace dkvins::test {

namespace {

// Runs tools/<script> SEQ TMP ARGS and renames TMP onto out when it succeeds.
BagWriteResult RunWriter(const std::string& script, const std::filesystem::path& seq, const std::filesystem::path& out,
                         const std::string& args) {
  BagWriteResult r;
  if (std::filesystem::exists(out)) {  // written earlier in this scratch folder
    r.ok = true;
    return r;
  }
  // Written under a name of this process, then renamed: tests running in parallel (ctest -j)
  // may write the same bag at once, and each sees either none or a complete one.
  const std::string tmp = out.string() + "." + std::to_string(getpid()) + ".tmp";
  const std::filesystem::path log = tmp + ".log";
  const std::string cmd = "/usr/bin/python3 '" + (SourceDir() / "tools" / script).string() + "' '" + seq.string() +
                          "' '" + tmp + "' " + args + " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.log = cmd + "\n" + ss.str();
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.tool_missing = code == 77 || code == 127 || !std::filesystem::exists("/usr/bin/python3");
  std::error_code ec;
  std::filesystem::remove(log, ec);
  r.ok = code == 0 && std::filesystem::exists(tmp);
  if (r.ok) std::filesystem::rename(tmp, out, ec);
  r.ok = r.ok && !ec;
  if (!r.ok) std::filesystem::remove_all(tmp, ec);
  return r;
}

}  // namespace

BagWriteResult WriteEurocBag(const std::filesystem::path& seq, const std::filesystem::path& bag,
                             const std::string& compression, const std::string& encoding,
                             const std::string& extra_args) {
  return RunWriter("euroc_to_rosbag.py", seq, bag, "--compression " + compression + " --encoding " + encoding + " " + extra_args);
}

BagWriteResult WriteEurocRosbag2(const std::filesystem::path& seq, const std::filesystem::path& dir,
                                 const std::string& encoding, const std::string& extra_args) {
  return RunWriter("euroc_to_rosbag2.py", seq, dir, "--encoding " + encoding + " " + extra_args);
}

}  // namespace dkvins::test
