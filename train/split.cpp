#include "train/split.h"

#include <nlohmann/json.hpp>

namespace meshret::data {

namespace {

// The strings of list `key` of object `s`; "" when it is fine, else what is wrong.
std::string strings(const nlohmann::json& s, const char* key, std::vector<std::string>& out) {
  if (!s.contains(key)) return "";
  const nlohmann::json& list = s.at(key);
  if (!list.is_array()) return std::string("\"split\".\"") + key + "\" is not a list";
  for (size_t i = 0; i < list.size(); ++i) {
    if (!list[i].is_string())
      return std::string("\"split\".\"") + key + "\"[" + std::to_string(i) + "] is not a string";
    out.push_back(list[i].get<std::string>());
  }
  return "";
}

}  // namespace

SplitReadResult read_split_json(const std::string& text, const std::string& name) {
  SplitReadResult r;
  // nlohmann's exception message names the byte where parsing failed.
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    r.error = name + ": not valid JSON (" + e.what() + ")";
    return r;
  }
  if (!j.is_object()) return r.error = name + ": expected a JSON object at the top", r;
  if (!j.contains("split")) return r;
  const nlohmann::json& s = j.at("split");
  if (!s.is_object()) return r.error = name + ": \"split\" is not an object", r;
  for (const auto& [key, list] : {std::pair{"train_characters", &r.split.train_characters},
                                  std::pair{"test_characters", &r.split.test_characters},
                                  std::pair{"train_clips", &r.split.train_clips},
                                  std::pair{"test_clips", &r.split.test_clips}})
    if (std::string e = strings(s, key, *list); !e.empty()) {
      r.split = Split{};
      r.error = name + ": " + e;
      return r;
    }
  return r;
}

}  // namespace meshret::data
