#pragma once
// A dataset's split of characters and clips into training and test sets: the "split" object of
// DIR/manifest.json or of a split file given with --split-file (tools/mixamo_split.json):
//   {"split": {"train_characters": [...], "test_characters": [...],
//              "train_clips": [...], "test_clips": [...]}}   every list optional, of strings

#include <string>
#include <vector>

namespace meshret::data {

struct Split {
  std::vector<std::string> train_characters, test_characters, train_clips, test_clips;
  bool empty() const { return train_characters.empty() && test_characters.empty(); }
};

struct SplitReadResult {
  Split split;        // empty when the file has no "split" object
  std::string error;  // names the file and what is wrong with it; empty on success
  bool ok() const { return error.empty(); }
};

// Parses the JSON text of a manifest or split file; `name` stands for the file in messages.
SplitReadResult read_split_json(const std::string& text, const std::string& name);

}  // namespace meshret::data
