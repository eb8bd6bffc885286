// docs/config.md against the run config's defaults (run_defaults(), their one source): every
// documented key exists with the documented default, and every key is documented.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "hilorl/core/run_config.hpp"

namespace {

using hilorl::json;

// A documented default as JSON: the text itself where it is not JSON (`env.waypoints`).
json value_of(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::parse_error&) {
    return text;
  }
}

// The `backticked` parts of a table cell; without backticks, the cell as one JSON value or its
// comma-separated parts.
std::vector<std::string> parts_of(const std::string& cell) {
  std::vector<std::string> out;
  if (cell.find('`') != std::string::npos) {
    for (size_t open = cell.find('`'); open != std::string::npos; open = cell.find('`', open + 1)) {
      const size_t close = cell.find('`', open + 1);
      out.push_back(cell.substr(open + 1, close - open - 1));
      open = close;
    }
    return out;
  }
  if (json::accept(cell)) return {cell};  // one value with commas of its own: [64, 64]
  std::stringstream s(cell);
  for (std::string part; std::getline(s, part, ',');) out.push_back(part.substr(part.find_first_not_of(' ')));
  return out;
}

struct Row {
  std::vector<std::string> keys;  // full paths: `.episodes` after `joint.epochs` is joint.episodes
  std::vector<json> defaults;     // one per key
};

std::vector<Row> reference_rows() {
  std::ifstream f(HILORL_CONFIG_REFERENCE);
  EXPECT_TRUE(f) << HILORL_CONFIG_REFERENCE;
  std::vector<Row> rows;
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    const size_t key_end = line.find(" | "), default_end = line.find(" | ", key_end + 3);
    Row row;
    for (const std::string& k : parts_of(line.substr(2, key_end - 2)))
      row.keys.push_back(k[0] == '.' ? row.keys.front().substr(0, row.keys.front().rfind('.')) + k : k);
    for (const std::string& d : parts_of(line.substr(key_end + 3, default_end - key_end - 3))) row.defaults.push_back(value_of(d));
    if (row.defaults.size() == 1) row.defaults.resize(row.keys.size(), row.defaults.front());
    EXPECT_EQ(row.defaults.size(), row.keys.size()) << line;
    rows.push_back(row);
  }
  return rows;
}

json::json_pointer pointer(const std::string& key) {
  std::string p = "/" + key;
  for (char& c : p)
    if (c == '.') c = '/';
  return json::json_pointer(p);
}

// The keys a user sets: leaves, and objects that are free-form ({} by default) or documented whole.
void collect_keys(const json& j, const std::string& path, const std::set<std::string>& documented,
                  std::vector<std::string>& out) {
  if (!j.is_object() || j.empty() || documented.count(path)) {
    out.push_back(path);
    return;
  }
  for (auto it = j.begin(); it != j.end(); ++it) collect_keys(it.value(), path.empty() ? it.key() : path + "." + it.key(), documented, out);
}

TEST(ConfigReference, EveryDocumentedKeyHasItsDefault) {
  const json& defaults = hilorl::run_defaults();
  const std::vector<Row> rows = reference_rows();
  ASSERT_GT(rows.size(), 30u);
  for (const Row& row : rows)
    for (size_t i = 0; i < row.keys.size() && i < row.defaults.size(); ++i) {
      ASSERT_TRUE(defaults.contains(pointer(row.keys[i]))) << row.keys[i] << " is documented but not a key";
      EXPECT_EQ(defaults.at(pointer(row.keys[i])), row.defaults[i]) << row.keys[i];
    }
}

TEST(ConfigReference, EveryKeyIsDocumented) {
  std::set<std::string> documented;
  for (const Row& row : reference_rows()) documented.insert(row.keys.begin(), row.keys.end());
  std::vector<std::string> keys;
  collect_keys(hilorl::run_defaults(), "", documented, keys);
  for (const std::string& k : keys) EXPECT_TRUE(documented.count(k)) << k << " is missing from docs/config.md";
}

}  // namespace
