#include "static_files.h"

#include <fstream>
#include <sstream>

#include "ddrive/api/problem.h"

namespace ddrive::server {

namespace fs = std::filesystem;

StaticFiles::StaticFiles(fs::path root) : root_(std::move(root)) {
  std::error_code error;
  const fs::path canonical = fs::weakly_canonical(root_, error);
  if (!error) root_ = canonical;
}

std::vector<std::string> StaticFiles::missing_packages() const {
  // What index.html loads from node_modules (its import map and stylesheet).
  static constexpr std::string_view kRequired[] = {"node_modules/uplot/dist/uPlot.esm.js",
                                                   "node_modules/uplot/dist/uPlot.min.css"};
  std::vector<std::string> missing;
  std::error_code error;
  for (std::string_view file : kRequired) {
    if (!fs::is_regular_file(root_ / file, error)) missing.emplace_back(file);
  }
  return missing;
}

std::string_view StaticFiles::mime_type(std::string_view extension) {
  struct Entry {
    std::string_view extension, type;
  };
  static constexpr Entry kTypes[] = {
      {".html", "text/html; charset=utf-8"},
      {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".gif", "image/gif"},
      {".ico", "image/x-icon"},
      {".webp", "image/webp"},
      {".woff", "font/woff"},
      {".woff2", "font/woff2"},
      {".txt", "text/plain; charset=utf-8"},
      {".csv", "text/csv; charset=utf-8"},
      {".yaml", "application/yaml"},
      {".wasm", "application/wasm"},
      {".webmanifest", "application/manifest+json"},
  };
  for (const Entry& entry : kTypes) {
    if (entry.extension == extension) return entry.type;
  }
  return "application/octet-stream";
}

api::Response StaticFiles::serve(std::string_view path, std::string_view if_none_match) const {
  if (path.empty() || path.front() != '/' || path.find("..") != std::string_view::npos ||
      path.find('\0') != std::string_view::npos || path.find('\\') != std::string_view::npos) {
    return api::problem(404, "no such file");
  }
  std::string relative(path.substr(1));
  if (relative.empty() || relative.back() == '/') relative += "index.html";
  fs::path file = root_ / relative;
  std::error_code error;
  if (fs::is_directory(file, error)) file /= "index.html";
  const fs::path canonical = fs::weakly_canonical(file, error);
  const auto [root_end, unused] =
      std::mismatch(root_.begin(), root_.end(), canonical.begin(), canonical.end());
  if (error || root_end != root_.end() || !fs::is_regular_file(canonical, error)) {
    return api::problem(404, "no such file");
  }
  const auto size = fs::file_size(canonical, error);
  const auto mtime = fs::last_write_time(canonical, error);
  if (error) return api::problem(404, "no such file");
  std::ostringstream etag;
  etag << '"' << std::hex << size << '-'
       << static_cast<unsigned long long>(mtime.time_since_epoch().count()) << '"';

  api::Response response;
  const std::string extension = canonical.extension().string();
  response.content_type = std::string(mime_type(extension));
  response.headers.emplace_back("ETag", etag.str());
  response.headers.emplace_back("Cache-Control", extension == ".html" || extension == ".htm"
                                                     ? "no-cache"
                                                     : "public, max-age=3600");
  response.headers.emplace_back("X-Content-Type-Options", "nosniff");
  if (!if_none_match.empty() && if_none_match == etag.str()) {
    response.status = 304;
    return response;
  }
  std::ifstream in(canonical, std::ios::binary);
  if (!in) return api::problem(404, "no such file");
  response.body.resize(static_cast<std::size_t>(size));
  in.read(response.body.data(), static_cast<std::streamsize>(size));
  response.body.resize(static_cast<std::size_t>(in.gcount()));
  return response;
}

}  // namespace ddrive::server
