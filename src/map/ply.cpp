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

std::string RestName(int k) { return "f_rest_" + std::to_string(k); }

}  // namespace

void WritePly(const std::string& path, const GaussianSet& set) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\nelement vertex " << set.size() << "\n";
    const int K = ShRestPerChannel(set.sh_degree), rest = 3 * K;
    for (int i = 0; i < 9; ++i) out << "property float " << kProps[i] << "\n";
    for (int k = 0; k < rest; ++k) out << "property float " << RestName(k) << "\n";
    for (size_t i = 9; i < std::size(kProps); ++i) out << "property float " << kProps[i] << "\n";
    out << "end_header\n";
    std::vector<float> row(std::size(kProps) + rest);
    for (const Gaussian& g : set.gaussians) {
      for (int k = 0; k < 3; ++k) row[k] = float(g.p[kMean + k]);
      row[3] = row[4] = row[5] = 0.f;
      for (int c = 0; c < 3; ++c) {
        const double colour = g.p[kColour + (set.channels == 3 ? c : 0)];
        row[6 + c] = float((colour - 0.5) / kShC0);
      }
      for (int c = 0; c < 3 && K > 0; ++c)
        for (int j = 0; j < K; ++j) {
          const int src = (set.channels == 3 ? c : 0) * K + j;
          row[9 + c * K + j] = g.sh_rest.empty() ? 0.f : float(g.sh_rest[src]);
        }
      float* tail = row.data() + 9 + rest;
      tail[0] = float(g.p[kOpacity]);
      for (int k = 0; k < 3; ++k) tail[1 + k] = float(g.p[kLogScale + k]);
      const Quat q = g.rotation();
      tail[4] = float(q.w());
      tail[5] = float(q.x());
      tail[6] = float(q.y());
      tail[7] = float(q.z());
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
  int rest = 0, rest_named = 0;
  while (index.count(RestName(rest))) ++rest;
  for (const auto& [name, i] : index)
    if (name.rfind("f_rest_", 0) == 0 && ++rest_named > rest)
      throw DataError(path + ": f_rest properties must be f_rest_0 .. f_rest_N-1 (found '" + name + "' with only " +
                      std::to_string(rest) + " in sequence)");
  int degree = 0;
  while (degree <= kMaxShDegree && 3 * ShRestPerChannel(degree) != rest) ++degree;
  if (degree > kMaxShDegree)
    throw DataError(path + ": " + std::to_string(rest) +
                    " f_rest properties; SH degree 0, 1, 2 or 3 has 0, 9, 24 or 45");
  const int K = ShRestPerChannel(degree);
  std::vector<int> rest_index(rest);
  for (int k = 0; k < rest; ++k) rest_index[k] = index[RestName(k)];
  GaussianSet set;
  set.channels = 1;
  set.sh_degree = degree;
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
    if (K > 0) {
      g.sh_rest.resize(3 * K);
      for (int k = 0; k < 3 * K; ++k) g.sh_rest[k] = row[rest_index[k]];
      for (int j = 0; j < K && set.channels == 1; ++j)
        if (g.sh_rest[j] != g.sh_rest[K + j] || g.sh_rest[j] != g.sh_rest[2 * K + j]) set.channels = 3;
    }
    set.gaussians.push_back(g);
  }
  if (set.channels == 1)
    for (Gaussian& g : set.gaussians)
      if (!g.sh_rest.empty()) g.sh_rest.resize(K);  // channel 0's
  return set;
}

}  // namespace dkvins::map
