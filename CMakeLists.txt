cmake_minimum_required(VERSION 3.20)
project(levelmorph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the Python module links the static layers

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# "Release" here means optimised with assertions kept: the tests rely on them.
set(CMAKE_CXX_FLAGS_RELEASE "-O2")

option(LM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(LM_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(LM_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra)
# No code reads errno after a maths function. Without this, each sqrt carries a branch to a libm call for
# negative arguments, and loops that take one do not vectorise (the analytic distances of the morph).
# Nor does any code read the floating-point exception flags: with -fno-trapping-math a comparison may be
# computed on both branches and blended, which vectorises loops of selects. Neither flag changes a value.
# -fopenmp-simd: "omp simd" loops vectorise in every target, also those without OpenMP threads.
add_compile_options(-fno-math-errno -fno-trapping-math -fopenmp-simd)
if(LM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenMP REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)

# One static library per layer; each globs its own folder so layers can grow independently.
function(lm_layer name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT srcs)  # a layer still being written: header-only for now
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${name} INTERFACE OpenMP::OpenMP_CXX ${ARGN})
    return()
  endif()
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC OpenMP::OpenMP_CXX ${ARGN})
endfunction()

lm_layer(lm_grid src/grid)
lm_layer(lm_geometry src/geometry)
lm_layer(lm_surface src/surface lm_grid)
lm_layer(lm_levelset src/levelset lm_geometry lm_grid)
lm_layer(lm_io src/io lm_grid)
# OpenVDB is heavy to compile against and to load (about 65 ms at every program start): it is linked
# only into the levelmorph_vdb module, which lm_vdb (writeVdb / readVdb) opens on first use.
file(GLOB lm_vdb_module_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/vdb/*.cpp)
add_library(levelmorph_vdb MODULE ${lm_vdb_module_srcs})
set_target_properties(levelmorph_vdb PROPERTIES PREFIX "")
target_link_libraries(levelmorph_vdb PRIVATE lm_io lm_grid OpenVDB::openvdb)
lm_layer(lm_vdb src/io/vdb_loader lm_grid ${CMAKE_DL_LIBS})
target_compile_definitions(lm_vdb PRIVATE LM_VDB_MODULE_PATH="$<TARGET_FILE:levelmorph_vdb>")
add_dependencies(lm_vdb levelmorph_vdb)
install(TARGETS levelmorph_vdb LIBRARY DESTINATION lib/levelmorph)
# Files by extension (file_io.h: loadSolid, readGrid, writeGrid, writeSurface): above lm_io, since it reaches
# the OpenVDB loader, whose module links lm_io, and the solid spec parser.
lm_layer(lm_files src/io/files lm_io lm_vdb lm_geometry)

# Flow evaluation (OpenFOAM back end, geometric and external-command objectives) and design (micro-GA,
# evaluation store, reports). Each globs its folder tree.
# Workflows over the kernel (morph to a folder, ...): what the CLI and the scripting layers call.
lm_layer(lm_workflow src/workflow lm_levelset lm_surface lm_io lm_vdb nlohmann_json::nlohmann_json)
lm_layer(lm_flow src/flow lm_levelset lm_surface lm_io lm_geometry nlohmann_json::nlohmann_json)
lm_layer(lm_design src/design lm_flow lm_workflow lm_levelset lm_surface lm_io lm_geometry nlohmann_json::nlohmann_json
         SQLite::SQLite3)
# The scripting API (include/levelmorph/api.h): the operations table, option tables and what the operations
# run, in no interpreter's terms. The Lua bindings (levelmorph run script.lua) and the Python module
# (python/) are thin layers over it.
lm_layer(lm_api src/api lm_design lm_flow lm_workflow lm_levelset lm_surface lm_files lm_io lm_vdb lm_geometry
         nlohmann_json::nlohmann_json)
lm_layer(lm_lua src/lua lm_api PkgConfig::LUA)

add_library(levelmorph_core INTERFACE)
target_link_libraries(levelmorph_core INTERFACE lm_design lm_flow lm_workflow lm_levelset lm_surface lm_files lm_io lm_vdb
                      lm_geometry lm_grid)

add_subdirectory(apps/levelmorph)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()

enable_testing()
add_subdirectory(tests)
if(LM_BENCH)
  add_subdirectory(bench)
endif()
if(LM_FUZZ)
  add_subdirectory(fuzz)
endif()
