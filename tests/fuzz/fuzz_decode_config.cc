// libFuzzer: request bodies through the bounded parser and the config decoder. Every input
// must end in a config or in one of the documented errors, never in a crash or a hang.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json document = ddrive::api::parse_json(text);
    const ddrive::RunConfig config = ddrive::api::decode_config(document);
    // The round trip must hold for every accepted config.
    const ddrive::RunConfig again = ddrive::api::decode_config(ddrive::api::encode_config(config));
    if (again.dt != config.dt || again.duration != config.duration) __builtin_trap();
    (void)ddrive::api::patch_config(config, document);
  } catch (const ddrive::api::ApiError&) {
  } catch (const ddrive::ConfigError&) {
  }
  return 0;
}
