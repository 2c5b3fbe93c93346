#include "map/ply.h"

#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace dkvins::map {
namespace {

const char* const kProps[] = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2", "opacity",
                              "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"};

}  // namespace

void WritePly(const std::string& path, const GaussianSet& set) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\nelement vertex " << set.size() << "\n";
    for (const char* p : kProps) out << "property float " << p << "\n";
    out << "end_header\n";
    std::vector<float> row(std::size(kProps));
    for (const Gaussian& g : set.gaussians) {
      for (int k = 0; k < 3; ++k) row[k] = float(g.p[kMean + k]);
      row[3] = row[4] = row[5] = 0.f;
      for (int c = 0; c < 3; ++c) {
        const double colour = g.p[kColour + (set.channels == 3 ? c : 0)];
        row[6 + c] = float((colour - 0.5) / kShC0);
      }
      row[9] = float(g.p[kOpacity]);
      for (int k = 0; k < 3; ++k) row[10 + k] = float(g.p[kLogScale + k]);
      const Quat q = g.rotation();
      row[13] = float(q.w());
      row[14] = float(q.x());
      row[15] = float(q.y());
      row[16] = float(q.z());
      out.write(reinterpret_cast<const char*>(row.data()), std::streamsize(row.size() * sizeof(float)));
    }
  });
}

GaussianSet ReadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open");
  std::string line;
  std::getline(in, line);
  if (line != "ply") throw DataError(path + ": not a PLY file (first line is not 'ply')");
  size_t count = 0;
  bool in_vertex = false, binary_le = false;
  std::map<std::string, int> index;
  int props = 0;
  while (std::getline(in, line)) {
    if (line == "end_header") break;
    std::istringstream ls(line);
    std::string w, type, name;
    ls >> w;
    if (w == "format") {
      ls >> type;
      binary_le = type == "binary_little_endian";
    } else if (w == "element") {
      ls >> name >> count;
      in_vertex = name == "vertex";
      if (!in_vertex) throw DataError(path + ": only a 'vertex' element is supported, found '" + name + "'");
    } else if (w == "property" && in_vertex) {
      ls >> type >> name;
      if (type != "float" && type != "float32")
        throw DataError(path + ": property '" + name + "' is " + type + ", expected float");
      index[name] = props++;
    }
  }
  if (!binary_le) throw DataError(path + ": expected format binary_little_endian 1.0");
  for (const char* p : kProps)
    if (!index.count(p) && std::strncmp(p, "n", 1) != 0) throw DataError(path + ": missing property '" + p + "'");
  GaussianSet set;
  set.channels = 1;
  std::vector<float> row(props);
  for (size_t i = 0; i < count; ++i) {
    if (!in.read(reinterpret_cast<char*>(row.data()), std::streamsize(row.size() * sizeof(float))))
      throw DataError(path + ": truncated after " + std::to_string(i) + " of " + std::to_string(count) + " vertices");
    Gaussian g;
    const char* const axes[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) g.p[kMean + k] = row[index[axes[k]]];
    for (int c = 0; c < 3; ++c) g.p[kColour + c] = 0.5 + kShC0 * row[index["f_dc_" + std::to_string(c)]];
    g.p[kOpacity] = row[index["opacity"]];
    for (int k = 0; k < 3; ++k) g.p[kLogScale + k] = row[index["scale_" + std::to_string(k)]];
    for (int k = 0; k < 4; ++k) g.p[kRotation + k] = row[index["rot_" + std::to_string(k)]];
    if (g.p[kColour] != g.p[kColour + 1] || g.p[kColour] != g.p[kColour + 2]) set.channels = 3;
    set.gaussians.push_back(g);
  }
  return set;
}

}  // namespace dkvins::map
