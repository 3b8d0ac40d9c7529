// Shared by the format parsers' tests: fixtures that Debian's Python writes at test time, and
// corrupted copies of a good file.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include "common/error.h"

namespace sgdrive {

// Runs `script` with Debian's python3 (where python3-numpy installs; a pyenv python3 earlier on
// PATH has no numpy) and the path of a fresh folder as its argument; returns the folder.
inline std::filesystem::path python_fixtures(const std::string& name, const char* script) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("sgdrive-" + name + "-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "make.py") << script;
  const std::string command = "/usr/bin/python3 " + (dir / "make.py").string() + " " + dir.string();
  if (std::system(command.c_str()) != 0) ADD_FAILURE() << name << ": the fixture script failed (python3-numpy needed)";
  return dir;
}

// The NAVSIM download that tests/navsim/fixtures/navsim_download.py writes (maps, logs, a scene
// filter), made once per test binary.
inline const std::filesystem::path& navsim_download() {
  static const std::filesystem::path dir = [] {
    std::ifstream in(std::string(SGDRIVE_SOURCE_DIR) + "/tests/navsim/fixtures/navsim_download.py");
    const std::string script((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::filesystem::path made = python_fixtures("navsim-download", script.c_str());
    static const std::string remove = made.string();
    std::atexit([] { std::filesystem::remove_all(remove); });
    return made;
  }();
  return dir;
}

// Every truncation of `good`, then `corruptions` single-byte corruptions at pseudo-random places
// (a fixed linear congruential sequence): `parse` must return or throw sgdrive's Error, nothing
// else. Returns how many copies threw.
inline int expect_clean_failures(const std::string& good, uint64_t seed, int corruptions,
                                 const std::function<void(const std::string&)>& parse) {
  int errors = 0;
  auto attempt = [&](const std::string& bytes) {
    try {
      parse(bytes);
    } catch (const Error&) {
      ++errors;
    }
  };
  for (size_t n = 0; n < good.size(); ++n) attempt(good.substr(0, n));
  uint64_t state = seed;
  for (int i = 0; i < corruptions; ++i) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    std::string bytes = good;
    bytes[(state >> 33) % bytes.size()] = char(state >> 13);
    attempt(bytes);
  }
  return errors;
}

}  // namespace sgdrive
