#include "io/landmark_ply.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/time.h"
#include "io/text_fields.h"

namespace dkvins::io {
namespace {

struct Property {
  std::string type, name;
};

int TypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// One value of PLY type t at p (little endian, as the host: checked at the call).
double ReadBinary(const std::string& t, const char* p) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof(v));
    return static_cast<double>(v);
  };
  if (t == "char" || t == "int8") return get(std::int8_t());
  if (t == "uchar" || t == "uint8") return get(std::uint8_t());
  if (t == "short" || t == "int16") return get(std::int16_t());
  if (t == "ushort" || t == "uint16") return get(std::uint16_t());
  if (t == "int" || t == "int32") return get(std::int32_t());
  if (t == "uint" || t == "uint32") return get(std::uint32_t());
  if (t == "float" || t == "float32") return get(float());
  return get(double());
}

struct Header {
  bool binary = false;
  Timestamp count = -1;  // int64 (text::ParseInt64)
  std::vector<Property> props;  // of the vertex element
};

Header ReadHeader(std::istream& in, const std::string& path) {
  std::string line;
  if (!std::getline(in, line) || text::Trim(line) != "ply") throw DataError(path + ": not a PLY file (no 'ply' line)");
  Header h;
  bool format = false, in_vertex = false;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    const auto tok = text::SplitWhitespace(line);
    if (tok.empty() || tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") {
      if (!format) throw DataError(path + ": PLY header has no format line");
      if (h.count < 0) throw DataError(path + ": PLY has no vertex element");
      return h;
    }
    const std::string where = fmt::format("{}:{}: ", path, n);
    if (tok[0] == "format") {
      if (tok.size() < 2 || (tok[1] != "ascii" && tok[1] != "binary_little_endian"))
        throw DataError(where + "PLY format '" + (tok.size() > 1 ? tok[1] : "") +
                        "' not supported (ascii or binary_little_endian)");
      h.binary = tok[1] == "binary_little_endian";
      format = true;
    } else if (tok[0] == "element") {
      if (tok.size() != 3) throw DataError(where + "bad element line");
      in_vertex = tok[1] == "vertex";
      if (in_vertex && (!text::ParseInt64(tok[2], &h.count) || h.count < 0))
        throw DataError(where + "bad vertex count '" + tok[2] + "'");
      if (!in_vertex && h.count < 0) throw DataError(where + "elements before 'vertex' are not supported");
    } else if (tok[0] == "property") {
      if (!in_vertex) continue;
      if (tok.size() != 3 || TypeSize(tok[1]) == 0)
        throw DataError(where + "vertex property '" + line + "' not supported (scalar PLY types only)");
      h.props.push_back({tok[1], tok[2]});
    } else {
      throw DataError(where + "unknown PLY header line '" + line + "'");
    }
  }
  throw DataError(path + ": PLY header has no end_header");
}

}  // namespace

void WriteLandmarkPly(const std::string& path, const std::vector<ColoredPoint>& points) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\ncomment dkvins landmarks, world frame, metres\n"
        << "element vertex " << points.size()
        << "\nproperty float x\nproperty float y\nproperty float z\n"
           "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
    static_assert(sizeof(float) == 4, "PLY float is 4 bytes");
    for (const ColoredPoint& c : points) {
      char rec[15];
      for (int k = 0; k < 3; ++k) {
        const float v = static_cast<float>(c.p_W(k));
        std::memcpy(rec + 4 * k, &v, 4);  // the targets built for are little endian
      }
      rec[12] = static_cast<char>(c.r);
      rec[13] = static_cast<char>(c.g);
      rec[14] = static_cast<char>(c.b);
      out.write(rec, sizeof(rec));
    }
  });
}

std::vector<ColoredPoint> ReadLandmarkPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open PLY file: " + std::strerror(errno));
  const Header h = ReadHeader(in, path);
  int ix[6] = {-1, -1, -1, -1, -1, -1};
  const char* names[6] = {"x", "y", "z", "red", "green", "blue"};
  int record = 0;
  std::vector<int> offset;
  for (size_t i = 0; i < h.props.size(); ++i) {
    for (int k = 0; k < 6; ++k)
      if (h.props[i].name == names[k]) ix[k] = static_cast<int>(i);
    offset.push_back(record);
    record += TypeSize(h.props[i].type);
  }
  if (ix[0] < 0 || ix[1] < 0 || ix[2] < 0) throw DataError(path + ": PLY vertex has no x, y, z properties");
  std::vector<ColoredPoint> out;
  out.reserve(static_cast<size_t>(std::min<Timestamp>(h.count, 1 << 24)));
  std::vector<double> v(h.props.size());
  std::vector<char> buf(static_cast<size_t>(record));
  std::string line;
  for (Timestamp i = 0; i < h.count; ++i) {
    if (h.binary) {
      if (!in.read(buf.data(), record))
        throw DataError(fmt::format("{}: PLY truncated at vertex {} of {}", path, i, h.count));
      for (size_t k = 0; k < v.size(); ++k) v[k] = ReadBinary(h.props[k].type, buf.data() + offset[k]);
    } else {
      if (!std::getline(in, line)) throw DataError(fmt::format("{}: PLY truncated at vertex {} of {}", path, i, h.count));
      const auto tok = text::SplitWhitespace(line);
      if (tok.size() != v.size())
        throw DataError(fmt::format("{}: PLY vertex {}: {} values, expected {}", path, i, tok.size(), v.size()));
      for (size_t k = 0; k < v.size(); ++k)
        if (!text::ParseDouble(tok[k], &v[k]))
          throw DataError(fmt::format("{}: PLY vertex {}: bad number '{}'", path, i, tok[k]));
    }
    ColoredPoint c;
    c.p_W = Vec3(v[static_cast<size_t>(ix[0])], v[static_cast<size_t>(ix[1])], v[static_cast<size_t>(ix[2])]);
    std::uint8_t* rgb[3] = {&c.r, &c.g, &c.b};
    for (int k = 0; k < 3; ++k)
      if (ix[3 + k] >= 0) *rgb[k] = static_cast<std::uint8_t>(std::clamp(v[static_cast<size_t>(ix[3 + k])], 0.0, 255.0));
    out.push_back(c);
  }
  return out;
}

}  // namespace dkvins::io
