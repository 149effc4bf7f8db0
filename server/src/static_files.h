// The dashboard's files: a GET of a path under the web directory, with MIME types, an ETag
// (size and modification time) for revalidation and caching headers.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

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
  // The files of the dashboard's npm packages (`npm ci` in web/ installs them) that the root
  // lacks, relative to it; without them the page draws no plot and says what to run.
  std::vector<std::string> missing_packages() const;
  static std::string_view mime_type(std::string_view extension);

 private:
  std::filesystem::path root_;
};

}  // namespace ddrive::server
