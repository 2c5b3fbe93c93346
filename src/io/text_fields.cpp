#include "io/text_fields.h"

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace dkvins::io::text {

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> SplitComma(const std::string& line, bool drop_trailing_empty) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t pos = line.find(',', start);
    out.push_back(Trim(line.substr(start, pos == std::string::npos ? std::string::npos : pos - start)));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  if (drop_trailing_empty && out.size() > 1 && out.back().empty()) out.pop_back();
  return out;
}

std::vector<std::string> SplitWhitespace(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream is(line);
  std::string tok;
  while (is >> tok) out.push_back(tok);
  return out;
}

bool ParseInt64(const std::string& text, Timestamp* v) {
  if (text.empty()) return false;
  const char* b = text.data();
  const char* e = b + text.size();
  if (*b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, *v);
  return ec == std::errc() && p == e;
}

bool ParseDouble(const std::string& text, double* v, bool require_finite) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return false;
  if (!require_finite) return true;
  return errno != ERANGE && std::isfinite(*v);
}

}  // namespace dkvins::io::text
