// `meshret render`: a contact sheet of a motion on a character, chosen frames seen from the
// front and from the side, arm vertices inside the torso painted red (train/pictures.h).
#pragma once

namespace meshret::cli {

// argv[0] is "render"; returns the process exit code (0 success, 1 failure, 2 bad usage).
int run_render_command(int argc, char** argv);

}  // namespace meshret::cli
