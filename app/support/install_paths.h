// Where the tools find what they ship with, and what they say they are. The rule is the same in the
// build tree and in any install prefix, so a copied or moved install keeps working:
//
//   resources: $ROBIAN_RESOURCES when set, else <executable's dir>/../share/robian
//              (P/bin/robian -> P/share/robian; the build tree mirrors this with a link
//              build/share/robian -> resources/, made at configure time).
//
// Nothing here is compiled in from the source tree.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace robian::app {

// The running executable's own path (/proc/self/exe); throws std::runtime_error if unreadable.
std::filesystem::path executable_path();

// The resources directory by the rule above; throws std::runtime_error naming every place it tried
// (and, for $ROBIAN_RESOURCES, the value) when none is a directory.
std::filesystem::path resource_dir();

// resource_dir() / relative, e.g. resource("experiments/paper.json").
std::filesystem::path resource(std::string_view relative);

// The project version (CMake's project(VERSION)) and the commit the binary was built from
// (`git describe --always --dirty`, "unknown" outside a checkout).
std::string_view version();
std::string_view commit();

// "robian 0.1.0 (commit 1a2b3c4d5e6f)": what --version prints.
std::string version_line(std::string_view tool);

}  // namespace robian::app
