#include "viewer/web_assets.h"

#include <string>

namespace dkvins::viewer {
namespace {
std::string_view ContentType(std::string_view path) {
  auto ends = [&](std::string_view s) { return path.size() >= s.size() && path.substr(path.size() - s.size()) == s; };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  return "application/octet-stream";
}

std::vector<WebAsset> BuildIndex() {
  std::vector<WebAsset> out;
  for (const auto& [path, data] : EmbeddedWebFiles()) out.push_back({path, ContentType(path), data});
  return out;
}
}  // namespace

const WebAsset* FindWebAsset(std::string_view path) {
  static const std::vector<WebAsset> index = BuildIndex();
  if (path == "/") path = "/index.html";
  for (const auto& a : index)
    if (a.path == path) return &a;
  return nullptr;
}

}  // namespace dkvins::viewer
