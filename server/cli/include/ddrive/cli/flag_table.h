// A program's command-line flags as one table: a row a flag, with the variable it sets, its
// help line, whether --help shows the default, and the values it takes. add_flags() puts the
// rows into a CLI11 app in their order.
//
//   using Flag = cli::Flag<std::string, double>;
//   const Flag flags[] = {
//       {"--host", &host, "bridge address"},
//       {"--rate", &rate, "[Hz] ENC lines", cli::kNoDefault, CLI::Range(1.0, 1000.0)},
//   };
//   cli::add_flags(app, flags);
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>

namespace ddrive::cli {

// Whether --help shows the value a flag's variable holds before parsing.
enum class Shown { kDefault, kNoDefault };
inline constexpr Shown kDefault = Shown::kDefault;
inline constexpr Shown kNoDefault = Shown::kNoDefault;

// One flag. T... are the types of the variables a table sets (each once: std::int64_t and long
// are one type here); a bool variable is a switch (--trace), any other takes a value.
template <class... T>
struct Flag {
  const char* name;
  std::variant<T*...> target;
  const char* help;
  Shown shown = kDefault;
  std::optional<CLI::Validator> check = std::nullopt;  // a value it refuses fails the parse
  const char* default_text = nullptr;  // what --help says of the default instead of the value
};

// Adds every row of `table` (an array or a container of Flag) to `app`, in its order.
template <class Table>
void add_flags(CLI::App& app, const Table& table) {
  for (const auto& flag : table) {
    CLI::Option* option = std::visit(
        [&](auto* target) {
          using Value = std::remove_pointer_t<decltype(target)>;
          if constexpr (std::is_same_v<Value, bool>) {
            return app.add_flag(flag.name, *target, flag.help);
          } else {
            return app.add_option(flag.name, *target, flag.help);
          }
        },
        flag.target);
    if (flag.check) option->check(*flag.check);
    if (flag.default_text) {
      option->default_str(flag.default_text);
    } else if (flag.shown == kDefault) {
      option->capture_default_str();
    }
  }
}

}  // namespace ddrive::cli
