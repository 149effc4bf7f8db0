// The routes an OpenAPI description names, as "METHOD /path/{param}" (e.g. "GET
// /api/v1/sessions/{id}"), read from the YAML of api/openapi.yaml: the tests that hold the
// spec against the route tables and the running server read it the same way.
#pragma once

#include <algorithm>
#include <cctype>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <string_view>

namespace ddrive::test {

inline std::set<std::string> openapi_routes(std::string_view yaml) {
  static const std::regex kPath(R"(^  (/\S*):\s*$)");
  static const std::regex kMethod(R"(^    (get|post|patch|delete|put):\s*$)");
  std::set<std::string> routes;
  std::string path;
  std::istringstream lines{std::string(yaml)};
  bool in_paths = false;
  for (std::string line; std::getline(lines, line);) {
    if (line == "paths:") {
      in_paths = true;
      continue;
    }
    if (!in_paths) continue;
    if (!line.empty() && line[0] != ' ') break;  // the next top-level key
    std::smatch match;
    if (std::regex_match(line, match, kPath)) path = match[1];
    if (std::regex_match(line, match, kMethod)) {
      std::string method = match[1];
      std::transform(method.begin(), method.end(), method.begin(),
                     [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
      routes.insert(method + " " + path);
    }
  }
  return routes;
}

}  // namespace ddrive::test
