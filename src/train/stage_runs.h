// How the run folders of SGDrive's stages point at each other (torch-free): a stage-2 or stage-3
// run holds world.json naming the stage-1 run whose VLM gives its query states, and takes its
// config, when none is given, from a section of that stage-1 run's config.
#pragma once

#include <string>

namespace sgdrive {

// The run folder that RUN/<file> names under `key` ({"<key>": "<folder>"}).
std::string linked_run(const std::string& run, const std::string& file, const std::string& key);

// Writes OUT/<file> naming `linked` (absolute) under `key`, or checks that the one there names it:
// a rerun must start from the same run.
void link_run(const std::string& out, const std::string& file, const std::string& key, const std::string& linked);

// The stage-1 run of a planner run folder (RUN/world.json).
std::string world_run_of(const std::string& planner_run);

// Writes OUT/world.json naming `world_run`, or checks that the one there names it.
void link_world_run(const std::string& out, const std::string& world_run);

// The config file of a stage run: `given` when set, else OUT/<section>.json, written once from
// the "<section>" of the stage-1 run's config.json ("{}", every default, when it has none and
// `optional`; an Error otherwise).
std::string stage_config_path(const std::string& given, const std::string& out, const std::string& world_run,
                              const std::string& section, bool optional);

}  // namespace sgdrive
