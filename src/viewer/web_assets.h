// The page (web/) and the JavaScript modules vendored from npm, embedded in the binary by the
// build (cmake/EmbedWebAssets.cmake): no files to install, no network at run time.
#pragma once
#include <string_view>
#include <utility>
#include <vector>

namespace dkvins::viewer {

struct WebAsset {
  std::string_view path;          // URL path, e.g. "/index.html", "/vendor/three.module.js"
  std::string_view content_type;
  std::string_view data;
};

// nullptr when no such file is embedded; "/" is "/index.html".
const WebAsset* FindWebAsset(std::string_view path);
// "" when every vendored module was embedded, else one line naming what is missing and the fix.
std::string_view MissingWebAssets();

// Generated: (URL path, bytes) of every embedded file.
const std::vector<std::pair<std::string_view, std::string_view>>& EmbeddedWebFiles();

}  // namespace dkvins::viewer
