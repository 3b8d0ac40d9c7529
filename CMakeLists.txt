cmake_minimum_required(VERSION 3.18)
project(sgdrive LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GEOS REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_library(STB_LIBRARY stb REQUIRED)

# One static library per pipeline stage: every .cpp under src/<dir>/ belongs to it, so adding a
# file needs no CMake edit.
function(sgdrive_library name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${dir}/*.cpp)
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()  # a stage not written yet
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()

# Torch-free libraries (DESIGN.md boundaries): they never include libtorch.
find_package(JPEG REQUIRED)  # libjpeg-turbo: camera JPEGs decoded as Pillow decodes them
find_package(PNG REQUIRED)
sgdrive_library(sgdrive_common common fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json
                Threads::Threads ${STB_LIBRARY} JPEG::JPEG PNG::PNG)
# configs/**/*.json compiled into the binary.
file(GLOB_RECURSE preset_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/configs/*.json)
set(presets_cpp ${CMAKE_BINARY_DIR}/generated/presets.cpp)
add_custom_command(OUTPUT ${presets_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${presets_cpp} -DCONFIG_DIR=${CMAKE_SOURCE_DIR}/configs
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_presets.cmake
  DEPENDS ${preset_files} ${CMAKE_SOURCE_DIR}/cmake/embed_presets.cmake)
target_sources(sgdrive_common PRIVATE ${presets_cpp})
sgdrive_library(sgdrive_geometry geometry sgdrive_common GEOS::geos_c)
sgdrive_library(sgdrive_scene scene sgdrive_geometry SQLite::SQLite3)
sgdrive_library(sgdrive_simworld simworld sgdrive_scene)
sgdrive_library(sgdrive_metrics metrics sgdrive_scene)
sgdrive_library(sgdrive_navsim navsim sgdrive_scene)  # NAVSIM / OpenScene formats (docs/reference/navsim.md §11)
sgdrive_library(sgdrive_agents agents sgdrive_metrics sgdrive_navsim)  # navsim: submission pickles
sgdrive_library(sgdrive_report report sgdrive_scene sgdrive_features PkgConfig::CAIRO)
# Model inputs and training targets from a Scene (docs/reference/sgdrive.md §2, §6): torch-free.
sgdrive_library(sgdrive_features features sgdrive_scene sgdrive_text)  # text: the InternVL system prompt
# Text side of the VLM (tokenizer, prompt template): torch-free, so `sgdrive tokenize` and its tests
# build fast.
find_package(ICU REQUIRED COMPONENTS uc)
pkg_check_modules(PCRE2 REQUIRED IMPORTED_TARGET libpcre2-8)
sgdrive_library(sgdrive_text text sgdrive_common PkgConfig::PCRE2 ICU::uc)

# Torch targets. Every translation unit of a torch target starts with one precompiled header
# (src/model/torch_pch.h): it halves the ~17 s a file including torch/torch.h costs. The header is
# compiled once, for sgdrive_model, and every other torch target reuses it (sgdrive_torch_target).
# The PCH costs a torch-free file more than it saves, so the CLI stays torch-free: its commands
# call torch work through plain-C++ headers of model/ and train/.
find_package(Torch REQUIRED)
sgdrive_library(sgdrive_model model sgdrive_text sgdrive_features sgdrive_common ${TORCH_LIBRARIES})
target_precompile_headers(sgdrive_model PRIVATE ${CMAKE_SOURCE_DIR}/src/model/torch_pch.h)
# Executables that run libtorch steps use tcmalloc. glibc's malloc maps every block above 32 MB
# afresh and unmaps it on free, so each step of stage 1b paid its attention scores in page faults
# (sys time about equal to user time): tcmalloc keeps freed spans for reuse, and a tiny stage-1b
# step went from 6.6 to 1.1 s on 2 cores. --no-as-needed: nothing calls it by name, it replaces malloc.
find_library(TCMALLOC_LIBRARY tcmalloc_minimal REQUIRED)
function(sgdrive_fast_allocator name)
  target_link_libraries(${name} PRIVATE -Wl,--push-state,--no-as-needed ${TCMALLOC_LIBRARY} -Wl,--pop-state)
endfunction()
function(sgdrive_torch_target name)
  target_link_libraries(${name} PRIVATE ${TORCH_LIBRARIES})
  target_precompile_headers(${name} REUSE_FROM sgdrive_model)
  sgdrive_fast_allocator(${name})
endfunction()

# Training (optimiser, schedules, checkpoints, the ego-MLP baseline, the world figure of a run): a
# torch target like model/.
sgdrive_library(sgdrive_train train sgdrive_model sgdrive_agents sgdrive_features sgdrive_report sgdrive_simworld
                ${TORCH_LIBRARIES})
target_precompile_headers(sgdrive_train REUSE_FROM sgdrive_model)

# The learned agents (the ego MLP, SGDrive's planner and its text answer) driving with a run's
# checkpoints: torch inside, plain-C++ headers (the agents/ interface), beside the torch-free agents/.
sgdrive_library(sgdrive_learned_agents learned_agents sgdrive_agents sgdrive_train sgdrive_model ${TORCH_LIBRARIES})
target_precompile_headers(sgdrive_learned_agents REUSE_FROM sgdrive_model)

# `sgdrive bench vlm | plan | train`: the time and memory of the model's pieces, a torch target
# like train/ (the CLI calls it through plain-C++ headers).
sgdrive_library(sgdrive_benchmarks benchmarks sgdrive_train sgdrive_model ${TORCH_LIBRARIES})
target_precompile_headers(sgdrive_benchmarks REUSE_FROM sgdrive_model)

# The benchmark loop of `sgdrive evaluate` and the demo: torch-free code, linking the learned agents.
sgdrive_library(sgdrive_evaluation evaluation sgdrive_agents sgdrive_learned_agents sgdrive_metrics sgdrive_navsim)
# The demo's pipeline, its ablations and its report.
sgdrive_library(sgdrive_pipeline pipeline sgdrive_evaluation sgdrive_report sgdrive_simworld sgdrive_train)

file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(sgdrive ${cli_srcs})
target_link_libraries(sgdrive PRIVATE sgdrive_simworld sgdrive_agents sgdrive_navsim sgdrive_report sgdrive_model sgdrive_train
                      sgdrive_evaluation sgdrive_pipeline sgdrive_benchmarks CLI11::CLI11)
sgdrive_fast_allocator(sgdrive)

option(SGDRIVE_TESTS "Build the tests" ON)
if(SGDRIVE_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test binary per library: tests/<dir>/*.cpp.
  function(sgdrive_tests dir)
    file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${dir}/*.cpp)
    if(srcs)
      add_executable(test_${dir} ${srcs})
      target_link_libraries(test_${dir} PRIVATE ${ARGN} GTest::gtest_main)
      target_compile_definitions(test_${dir} PRIVATE SGDRIVE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
      # No skip pattern: GoogleTest reports every test of a suite whose SetUpTestSuite threw as
      # "[  SKIPPED ]", and CMake's default pattern would turn that failure into a pass.
      gtest_discover_tests(test_${dir} DISCOVERY_TIMEOUT 60
                           PROPERTIES TIMEOUT 600 SKIP_REGULAR_EXPRESSION "^no test is ever skipped$")
    endif()
  endfunction()
  sgdrive_tests(common sgdrive_common)
  sgdrive_tests(geometry sgdrive_geometry)
  sgdrive_tests(scene sgdrive_scene)
  sgdrive_tests(simworld sgdrive_simworld sgdrive_metrics)
  sgdrive_tests(metrics sgdrive_metrics sgdrive_simworld)
  sgdrive_tests(navsim sgdrive_navsim sgdrive_simworld)  # world: data sets to export and import again
  sgdrive_tests(agents sgdrive_agents sgdrive_simworld)
  sgdrive_tests(report sgdrive_report)
  sgdrive_tests(features sgdrive_features sgdrive_simworld)
  sgdrive_tests(text sgdrive_text)
  foreach(dir vlm vlm_io world_model planner)  # the network; its checkpoint files and image preprocessing; the world model; the planner
    sgdrive_tests(${dir} sgdrive_model $<$<STREQUAL:${dir},vlm_io>:sgdrive_benchmarks>)
    if(TARGET test_${dir})
      sgdrive_torch_target(test_${dir})
    endif()
  endforeach()
  sgdrive_tests(evaluation sgdrive_evaluation sgdrive_simworld)  # scores a small generated world
  sgdrive_fast_allocator(test_evaluation)
  sgdrive_tests(train sgdrive_train sgdrive_learned_agents sgdrive_simworld)  # a small world to train on; the agents of its runs
  if(TARGET test_train)
    sgdrive_torch_target(test_train)
  endif()
  # libFuzzer targets for the parsers of outside files (fuzz/*_fuzz.cpp): clang builds them with
  # address and undefined-behaviour sanitizers from the parser's own sources; CTest replays the
  # regression inputs and fuzzes each for a few seconds (fuzz/run.sh; long runs: bench/fuzz.sh).
  find_program(SGDRIVE_CLANGXX NAMES clang++-14 clang++)
  if(SGDRIVE_CLANGXX)
    file(GLOB_RECURSE fuzz_headers CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/common/*.h ${CMAKE_SOURCE_DIR}/src/navsim/*.h
         ${CMAKE_SOURCE_DIR}/src/scene/*.h ${CMAKE_SOURCE_DIR}/src/geometry/*.h ${CMAKE_SOURCE_DIR}/src/train/train_config.h)
    function(sgdrive_fuzzer name)  # then the sources under src/ it needs
      set(out ${CMAKE_BINARY_DIR}/fuzz_${name})
      set(srcs ${CMAKE_SOURCE_DIR}/fuzz/${name}_fuzz.cpp)
      foreach(s ${ARGN})
        list(APPEND srcs ${CMAKE_SOURCE_DIR}/src/${s})
      endforeach()
      add_custom_command(OUTPUT ${out}
        COMMAND ${SGDRIVE_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined
                -I${CMAKE_SOURCE_DIR}/src ${srcs} -lfmt -o ${out}
        DEPENDS ${srcs} ${fuzz_headers} COMMENT "Building libFuzzer target fuzz_${name}")
      add_custom_target(fuzz_${name}_target ALL DEPENDS ${out})
      add_test(NAME fuzz_${name} COMMAND bash ${CMAKE_SOURCE_DIR}/fuzz/run.sh ${out} ${name} ${CMAKE_SOURCE_DIR} 10)
    endfunction()
    sgdrive_fuzzer(pickle navsim/pickle.cpp common/atomic_file.cpp)
    sgdrive_fuzzer(geopackage navsim/geopackage_geometry.cpp)
    sgdrive_fuzzer(pcd navsim/pcd.cpp common/atomic_file.cpp)
    sgdrive_fuzzer(scene_filter navsim/scene_filter.cpp common/atomic_file.cpp)
    sgdrive_fuzzer(config common/config.cpp common/atomic_file.cpp train/train_config.cpp)
    sgdrive_fuzzer(blobs scene/serialize.cpp geometry/polyline.cpp geometry/polygon.cpp geometry/geos_distance.cpp)
  endif()
  # The command line, end to end (bad input gives one clear error, generate → info → viz).
  file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cli/*.sh)
  foreach(t ${cli_tests})
    get_filename_component(tn ${t} NAME_WE)
    add_test(NAME cli_${tn} COMMAND bash ${t} $<TARGET_FILE:sgdrive> ${CMAKE_SOURCE_DIR})
  endforeach()
endif()

# Benchmarks (Google Benchmark): `cmake --build build --target bench_world && build/bench_world`.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(bench_world EXCLUDE_FROM_ALL ${CMAKE_SOURCE_DIR}/bench/world_bench.cpp)
  target_link_libraries(bench_world PRIVATE sgdrive_simworld benchmark::benchmark)
  add_executable(bench_metrics EXCLUDE_FROM_ALL ${CMAKE_SOURCE_DIR}/bench/metrics_bench.cpp)
  target_link_libraries(bench_metrics PRIVATE sgdrive_metrics sgdrive_simworld benchmark::benchmark)
endif()

# The cross-check against NAVSIM's own Python (tools/navsim_check/README.md): built on request only,
# `cmake --build build --target navsim_check`.
add_executable(navsim_check EXCLUDE_FROM_ALL ${CMAKE_SOURCE_DIR}/tools/navsim_check/driver.cpp)
target_link_libraries(navsim_check PRIVATE sgdrive_metrics sgdrive_simworld)
