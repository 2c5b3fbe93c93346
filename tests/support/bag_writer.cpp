#include "support/bag_writer.h"

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "support/test_paths.h"

namespace dkvins::test {

BagWriteResult WriteEurocBag(const std::filesystem::path& seq, const std::filesystem::path& bag,
                             const std::string& compression, const std::string& encoding,
                             const std::string& extra_args) {
  BagWriteResult r;
  if (std::filesystem::exists(bag)) {  // written earlier in this scratch folder
    r.ok = true;
    return r;
  }
  const std::filesystem::path log = bag.string() + ".log";
  const std::string cmd = "/usr/bin/python3 '" + (SourceDir() / "tools/euroc_to_rosbag.py").string() + "' '" +
                          seq.string() + "' '" + bag.string() + "' --compression " + compression + " --encoding " +
                          encoding + " " + extra_args + " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.log = cmd + "\n" + ss.str();
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.tool_missing = code == 77 || code == 127 || !std::filesystem::exists("/usr/bin/python3");
  r.ok = code == 0 && std::filesystem::exists(bag);
  return r;
}

}  // namespace dkvins::test
