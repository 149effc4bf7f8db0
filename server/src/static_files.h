// The dashboard's files: a GET of a path under the web directory, with MIME types, an ETag
// (size and modification time) for revalidation and caching headers.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "ddrive/api/http.h"

namespace ddrive::server {

class StaticFiles {
 public:
  explicit StaticFiles(std::filesystem::path root);

  // "/" serves index.html; a path with "..", a NUL or a backslash, or outside the root, 404.
  // HTML is "no-cache" (always revalidated, so a new build shows at once); other files may be
  // cached for an hour. `if_none_match` equal to the ETag gives 304.
  api::Response serve(std::string_view path, std::string_view if_none_match) const;

  const std::filesystem::path& root() const { return root_; }
  static std::string_view mime_type(std::string_view extension);

 private:
  std::filesystem::path root_;
};

}  // namespace ddrive::server
