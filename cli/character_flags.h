#pragma once
// The flags that say how to read a user's own character or motion: --joint-map FILE, --units U,
// --up AXIS, --forward AXIS (each with an optional prefix, e.g. --source-units for retarget's
// source), and the joint-map guess that `meshret inspect` prints.

#include <iosfwd>
#include <set>
#include <string>

#include "cli/args.h"
#include "train/dataset.h"

namespace meshret::cli {

// The flag names with `prefix` ("" or "source-"): joint-map, units, up, forward.
std::set<std::string> character_flags(const std::string& prefix = "");
// `flags` with character_flags() added.
std::set<std::string> with_character_flags(std::set<std::string> flags);
// Reads them; a bad value fails naming the flag.
geo::CharacterReadOptions character_read_options(const Args& args, const std::string& prefix = "");

// retarget's source: the --source-* flags, the joint map falling back to --joint-map (one map
// file may hold the names of several rigs).
geo::CharacterReadOptions source_read_options(const Args& args);

// The help text of the flags, for the commands' --help.
extern const char* kCharacterFlagsHelp;

// For `inspect`: the joint names of FILE (BVH, FBX), the guessed map as a file to save and edit
// (written to `out` when not empty) and what it lacks. Prints nothing for files whose names
// are Mixamo's already.
void print_joint_map_guess(const std::string& file, const std::string& out, std::ostream& os);

// For `inspect` on an FBX or glTF file: its animation (frames, frame rate, whether it reduces to
// the 22 joints, warnings), or that it has none. True when it has a usable one.
bool print_file_animation(const std::string& file, const geo::JointNameMap& joint_map, std::ostream& os);

}  // namespace meshret::cli
