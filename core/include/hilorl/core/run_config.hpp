// The configuration of a training run: every key with its default (docs/config.md documents
// them), embedded presets per environment, and overrides from a file and `--set key=value`.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/core/error.hpp"

namespace hilorl {

using json = nlohmann::json;

// A config document parsed strictly (sdk::parse_config: no NUL byte, no duplicate key, at most
// 64 levels deep, numbers in range); errors name `where` and the key path.
json parse_config(std::string_view text, const std::string& where);
// What parse_config throws for text that is not JSON at all.
struct ConfigSyntaxError : Error {
  using Error::Error;
};
// A config file's text; an unreadable or empty file is an error naming it.
std::string read_config_file(const std::string& path);
// A config file parsed with parse_config.
json read_config_json(const std::string& path);

// The defaults of every key (one JSON object).
const json& run_defaults();
// The embedded preset for an environment id ({} when there is none): the paper's settings,
// scaled to this machine.
json env_preset(const std::string& env_id);

// defaults <- preset(env) <- file <- sets, with unknown keys rejected (named, with a suggestion).
// `env_id` may be empty (then the file or the sets must give env.id). Each set is "a.b.c=value",
// value parsed as JSON when it parses, else taken as a string. `file_json` "" means no file;
// `file_name` names the file in errors.
json resolve_run_config(const std::string& env_id, const std::string& file_json, const std::vector<std::string>& sets,
                        const std::string& file_name = "run config");
// A run's stored config over the defaults: keys added since it was written get their defaults
// (which keep the behaviour of the build that wrote it). `where` names it in errors.
json complete_run_config(const json& stored, const std::string& where);
// The same over a resolved config (a run's config.json, for fine-tuning it) instead of the
// defaults and the preset; the environment stays the base's.
json resolve_run_config_over(const json& base, const std::string& file_json, const std::vector<std::string>& sets,
                             const std::string& file_name = "run config");
// Where two configs first differ, for errors: "key 'ppo.lr' is 0.005, now 0.01".
std::string first_difference(const json& was, const json& now);

}  // namespace hilorl
