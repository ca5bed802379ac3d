// --world of run and study: the world's error sources (lib/doc/world.md) by preset or file.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "nbv/sim/world.hpp"

namespace nbv::app {

/// Adds --world to `sub`, read into *spec (default "ideal").
void addWorldOption(CLI::App* sub, std::string* spec);

/// *world = the preset or the world file `spec` names. Otherwise prints "nbv <command>: error:
/// --world: <why>" and returns 2 (a usage error: a bad file, an unknown preset); 0 on success.
int resolveWorldOption(const std::string& command, const std::string& spec, World* world);

}  // namespace nbv::app
