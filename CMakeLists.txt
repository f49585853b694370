cmake_minimum_required(VERSION 3.22)
project(facecap VERSION 0.1.0 LANGUAGES C CXX)

# facecap: stereo webcam face performance capture driving a muscle-based face.
# One static library per core module (facecap_core_<module>), found by folder: a module exists
# once src/<module>/ holds a .cc file. The modules depend one way (see docs/architecture.md).

option(FACECAP_BUILD_STUDIO "Build the Dear ImGui studio (needs GL, GLFW, ImGui)" ON)
option(FACECAP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FACECAP_BUILD_BENCH "Build the Google Benchmark programs" ON)
# Parsing OpenCV, Eigen, nlohmann/json, GoogleTest and the standard library is a third of a fresh
# build's time: precompile them once per build folder (src/ and tests/precompiled_headers.h). Off by
# default: ccache cannot share precompiled headers between checkouts, and a warm cache is faster
# still; scripts/build.sh turns it on when the compiler cache is empty (a fresh machine).
option(FACECAP_PRECOMPILE_HEADERS "Precompile the third-party headers (faster fresh builds)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # ccache caches sources that use a precompiled header only with these sloppiness settings.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime ${CCACHE_PROGRAM})
endif()
add_compile_options(-Wall -Wextra)

# Sanitized builds (scripts/sanitize.sh, a build folder of their own): AddressSanitizer and
# UndefinedBehaviorSanitizer on every facecap source; any report fails the test. With
# FACECAP_BUILD_FUZZ (clang), the libFuzzer targets in fuzz/ and their bounded ctest runs.
option(FACECAP_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(FACECAP_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
set(FACECAP_FUZZ_SECONDS 5 CACHE STRING "Time bound of each fuzz target's ctest run (s)")
if(FACECAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FACECAP_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FACECAP_BUILD_FUZZ needs clang (libFuzzer): CXX=clang++ cmake ...")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(DC1394 REQUIRED IMPORTED_TARGET libdc1394-2)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)  # OSC streaming (Debian liblo-dev)

set(FACECAP_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "shared/ folder with licensed test meshes")

# What each module links (publicly): the modules it may use, then third-party libraries.
# Modules run one way: core -> capture -> calib -> tracking -> face -> perform -> io -> stream -> session -> app.
set(FACECAP_MODULES core capture calib tracking face perform io stream session)
set(facecap_core_DEPS Eigen3::Eigen ${OpenCV_LIBS} OpenMeshCore nlohmann_json::nlohmann_json Threads::Threads)
set(facecap_capture_DEPS core PkgConfig::DC1394)
set(facecap_calib_DEPS core capture)
set(facecap_tracking_DEPS core capture calib)
set(facecap_face_DEPS core)
set(facecap_perform_DEPS core face tracking)
set(facecap_io_DEPS core capture calib tracking face perform)
set(facecap_stream_DEPS core tracking face perform PkgConfig::LIBLO)
# session: the project's state and its operations on the job system (display-free; the studio is views over it).
set(facecap_session_DEPS core capture calib tracking face perform io stream)

set(FACECAP_MODULE_TARGETS)
foreach(module IN LISTS FACECAP_MODULES)
  file(GLOB _srcs CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/${module}/*.cc")
  if(_srcs)
    set(target facecap_core_${module})
    add_library(${target} STATIC ${_srcs})
    target_include_directories(${target} PUBLIC ${CMAKE_SOURCE_DIR}/include ${OpenCV_INCLUDE_DIRS})
    foreach(dep IN LISTS facecap_${module}_DEPS)
      if(dep IN_LIST FACECAP_MODULES)
        if(TARGET facecap_core_${dep})
          target_link_libraries(${target} PUBLIC facecap_core_${dep})
        endif()
      else()
        target_link_libraries(${target} PUBLIC ${dep})
      endif()
    endforeach()
    target_compile_definitions(${target} PUBLIC _USE_MATH_DEFINES)
    list(APPEND FACECAP_MODULE_TARGETS ${target})
  endif()
endforeach()
if(FACECAP_PRECOMPILE_HEADERS)
  # Every module compiles with the same flags, so they share the core module's precompiled header.
  target_precompile_headers(facecap_core_core PRIVATE ${CMAKE_SOURCE_DIR}/src/precompiled_headers.h)
  foreach(target IN LISTS FACECAP_MODULE_TARGETS)
    if(NOT target STREQUAL "facecap_core_core")
      target_precompile_headers(${target} REUSE_FROM facecap_core_core)
    endif()
  endforeach()
endif()
# The source tree's folders are compiled into one file only (core/assets.cc), so that the other
# sources are the same in every checkout and share the compiler cache.
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/core/assets.cc PROPERTIES
  COMPILE_DEFINITIONS FACECAP_SOURCE_DIR_VALUE="${CMAKE_SOURCE_DIR}")
# facecap_core: every module, for the app, tests and benchmarks.
add_library(facecap_core INTERFACE)
target_link_libraries(facecap_core INTERFACE ${FACECAP_MODULE_TARGETS})

# The command-line half of the app (no GL): one file per subcommand in src/app/commands/.
file(GLOB FACECAP_COMMAND_SRCS CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/app/commands/*.cc")
set(FACECAP_APP_SRCS ${CMAKE_SOURCE_DIR}/src/app/main.cc ${CMAKE_SOURCE_DIR}/src/app/command.cc ${FACECAP_COMMAND_SRCS})
add_executable(facecap ${FACECAP_APP_SRCS})
target_include_directories(facecap PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(facecap PRIVATE facecap_core)
if(FACECAP_PRECOMPILE_HEADERS)
  target_precompile_headers(facecap PRIVATE ${CMAKE_SOURCE_DIR}/src/precompiled_headers.h)
endif()

if(FACECAP_BUILD_STUDIO)
  find_package(OpenGL REQUIRED)
  find_package(glfw3 REQUIRED)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
  set(IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)
  add_library(facecap_imgui_backends STATIC
    ${IMGUI_BACKENDS}/imgui_impl_glfw.cpp ${IMGUI_BACKENDS}/imgui_impl_opengl3.cpp)
  target_include_directories(facecap_imgui_backends PUBLIC /usr/include/imgui/backends)
  target_link_libraries(facecap_imgui_backends PUBLIC PkgConfig::IMGUI glfw OpenGL::GL ${CMAKE_DL_LIBS})
  target_compile_options(facecap_imgui_backends PRIVATE -w)
  file(GLOB FACECAP_STUDIO_SRCS CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/app/studio/*.cc")
  target_sources(facecap PRIVATE ${FACECAP_STUDIO_SRCS})
  target_link_libraries(facecap PRIVATE facecap_imgui_backends)
  target_compile_definitions(facecap PRIVATE FACECAP_WITH_STUDIO=1)
endif()

if(FACECAP_BUILD_TESTS)
  enable_testing()
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_tmp)  # FACECAP_TEST_TMP: scratch space for tests
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # The paths the tests need, in one object (tests/test_paths.h is force-included everywhere).
  add_library(facecap_test_paths STATIC ${CMAKE_SOURCE_DIR}/tests/test_paths.cc)
  target_compile_definitions(facecap_test_paths PRIVATE
    FACECAP_SOURCE_DIR_VALUE="${CMAKE_SOURCE_DIR}"
    FACECAP_SHARED_DIR_VALUE="${FACECAP_SHARED_DIR}"
    FACECAP_EXE_VALUE="$<TARGET_FILE:facecap>"
    FACECAP_TEST_TMP_VALUE="${CMAKE_BINARY_DIR}/test_tmp")
  # Test code is glue around the library's hot paths: -O1 halves its compile time (the CI budget).
  set(FACECAP_TEST_OPTIMIZE $<$<CONFIG:Release>:-O1>)
  if(FACECAP_PRECOMPILE_HEADERS)
    # One precompiled header for every test executable (they all compile with the same flags); it
    # includes tests/test_paths.h, which is otherwise force-included.
    file(WRITE ${CMAKE_BINARY_DIR}/test_pch_owner.cc "// owns the tests' precompiled header\n")
    add_library(facecap_test_pch OBJECT ${CMAKE_BINARY_DIR}/test_pch_owner.cc)
    target_include_directories(facecap_test_pch PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(facecap_test_pch PRIVATE facecap_core_core GTest::gtest)
    target_compile_options(facecap_test_pch PRIVATE ${FACECAP_TEST_OPTIMIZE})
    target_precompile_headers(facecap_test_pch PRIVATE ${CMAKE_SOURCE_DIR}/tests/precompiled_headers.h)
  endif()
  # One executable and one ctest entry per tests/<module>/<name>_test.cc, named "<module>/<name>".
  foreach(module IN LISTS FACECAP_MODULES ITEMS app)
    file(GLOB _tests CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/tests/${module}/*_test.cc")
    foreach(test_src IN LISTS _tests)
      get_filename_component(name ${test_src} NAME_WE)
      string(REGEX REPLACE "_test$" "" name ${name})
      set(exe test_${module}_${name})
      add_executable(${exe} ${test_src})
      target_include_directories(${exe} PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src)
      # A module's tests link that module only (and what it uses); app tests link everything.
      if(TARGET facecap_core_${module})
        target_link_libraries(${exe} PRIVATE facecap_core_${module})
      else()
        target_link_libraries(${exe} PRIVATE facecap_core)
      endif()
      target_link_libraries(${exe} PRIVATE facecap_test_paths GTest::gtest GTest::gtest_main)
      target_compile_options(${exe} PRIVATE ${FACECAP_TEST_OPTIMIZE})
      if(FACECAP_PRECOMPILE_HEADERS)
        target_precompile_headers(${exe} REUSE_FROM facecap_test_pch)
      else()
        target_compile_options(${exe} PRIVATE -include ${CMAKE_SOURCE_DIR}/tests/test_paths.h)
      endif()
      add_test(NAME ${module}/${name} COMMAND ${exe})
      set_tests_properties(${module}/${name} PROPERTIES
        WORKING_DIRECTORY ${CMAKE_BINARY_DIR} TIMEOUT 900)
      if(module STREQUAL "app")
        add_dependencies(${exe} facecap)
      endif()
    endforeach()
  endforeach()
  # Every C++ source keeps the layout of .clang-format (skipped where clang-format is missing).
  add_test(NAME layout/clang_format COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-format.sh)
  set_tests_properties(layout/clang_format PROPERTIES SKIP_RETURN_CODE 77)
endif()

if(FACECAP_BUILD_FUZZ)
  enable_testing()
  # One libFuzzer target per loader: fuzz/<name>_fuzz.cc -> fuzz_<name>. The ctest entry
  # fuzz/<name> replays the seed corpus and the kept crashers (fuzz/corpus/<name>/), then fuzzes
  # for FACECAP_FUZZ_SECONDS into a scratch corpus; any crash, sanitizer report, leak, uncaught
  # exception other than facecap::Error, 10 s hang or 2 GB of memory fails it.
  file(GLOB _fuzzers CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/fuzz/*_fuzz.cc")
  foreach(fuzz_src IN LISTS _fuzzers)
    get_filename_component(name ${fuzz_src} NAME_WE)
    string(REGEX REPLACE "_fuzz$" "" name ${name})
    add_executable(fuzz_${name} ${fuzz_src})
    target_include_directories(fuzz_${name} PRIVATE ${CMAKE_SOURCE_DIR}/fuzz)
    # Each target links the module its loader lives in (and what that module uses), no more.
    if(name MATCHES "^mesh_")
      set(_module core)
    elseif(name MATCHES "^(take_json|take_timestamps)$")
      set(_module capture)
    elseif(name MATCHES "^(rig_yaml|tsai_points)$")
      set(_module calib)
    elseif(name MATCHES "^(muscle_rig|expressions|landmarks)$")
      set(_module face)
    elseif(name MATCHES "^(layout|colour_predicate)$")
      set(_module tracking)
    elseif(name STREQUAL "setup_json")
      set(_module perform)
    else()
      set(_module io)
    endif()
    target_link_libraries(fuzz_${name} PRIVATE facecap_core_${_module})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    if(FACECAP_PRECOMPILE_HEADERS)
      target_precompile_headers(fuzz_${name} REUSE_FROM facecap_core_core)
    endif()
    set(_scratch ${CMAKE_BINARY_DIR}/fuzz_corpus/${name})
    file(MAKE_DIRECTORY ${_scratch})
    add_test(NAME fuzz/${name}
             COMMAND fuzz_${name} -max_total_time=${FACECAP_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
                     -print_final_stats=1 ${_scratch} ${CMAKE_SOURCE_DIR}/fuzz/corpus/${name})
    set_tests_properties(fuzz/${name} PROPERTIES TIMEOUT 300 WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
                         ENVIRONMENT "TMPDIR=${_scratch}/..")
  endforeach()
endif()

if(FACECAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB _benches CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/bench/*_bench.cc")
  foreach(bench_src IN LISTS _benches)
    get_filename_component(name ${bench_src} NAME_WE)
    add_executable(${name} ${bench_src})
    target_link_libraries(${name} PRIVATE facecap_core benchmark::benchmark benchmark::benchmark_main)
  endforeach()
endif()
