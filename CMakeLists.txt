cmake_minimum_required(VERSION 3.18)
project(spamguv VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(SPAMGUV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPAMGUV_TESTS "Build the test suite" ON)

find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
pkg_check_modules(SLEPC REQUIRED IMPORTED_TARGET SLEPc)
find_package(MPI REQUIRED COMPONENTS C CXX)
set(HDF5_PREFER_PARALLEL ON)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)
# Qhull (reentrant C library): the particles' triangulation of the cotangent Laplacian
find_path(QHULL_INCLUDE_DIR libqhull_r/libqhull_r.h REQUIRED)
find_library(QHULL_R_LIBRARY qhull_r REQUIRED)

# the revision is read at every build (not only at configure time), into a generated source
set(SPAMGUV_REVISION_SOURCE ${CMAKE_BINARY_DIR}/generated/revision.cpp)
add_custom_target(spamguv_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${SPAMGUV_REVISION_SOURCE} -P ${CMAKE_SOURCE_DIR}/cmake/revision.cmake
  BYPRODUCTS ${SPAMGUV_REVISION_SOURCE} COMMENT "Reading the source revision" VERBATIM)

add_library(spamguv_warnings INTERFACE)
target_compile_options(spamguv_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
if(SPAMGUV_SANITIZE)
  # -O1 in the Debug build: at -O0 the instrumented, uninlined Eigen expressions make the unit
  # tests more than five times slower; -O2 runs no faster than -O1 and compiles much longer
  target_compile_options(spamguv_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    $<$<CONFIG:Debug>:-O1>)
  target_link_options(spamguv_warnings INTERFACE -fsanitize=address,undefined)
endif()

file(GLOB_RECURSE SPAMGUV_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM SPAMGUV_SOURCES ${CMAKE_SOURCE_DIR}/src/app/main.cpp)
# The solvers' default settings (options/defaults/*.opts), compiled in as text
file(GLOB SPAMGUV_DEFAULT_OPTIONS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/options/defaults/*.opts)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SPAMGUV_DEFAULT_OPTIONS})
set(SPAMGUV_DEFAULTS_TABLE "")
foreach(file ${SPAMGUV_DEFAULT_OPTIONS})
  get_filename_component(name ${file} NAME_WE)
  file(READ ${file} text)
  string(APPEND SPAMGUV_DEFAULTS_TABLE "      {\"${name}\", R\"spamguv(${text})spamguv\"},\n")
endforeach()
set(SPAMGUV_DEFAULTS_SOURCE ${CMAKE_BINARY_DIR}/generated/option_defaults_data.cpp)
configure_file(${CMAKE_SOURCE_DIR}/cmake/option_defaults_data.cpp.in ${SPAMGUV_DEFAULTS_SOURCE} @ONLY)

add_library(spamguv_core STATIC ${SPAMGUV_SOURCES} ${SPAMGUV_REVISION_SOURCE} ${SPAMGUV_DEFAULTS_SOURCE})
add_dependencies(spamguv_core spamguv_revision)
target_include_directories(spamguv_core PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_compile_definitions(spamguv_core PUBLIC
  SPAMGUV_VERSION="${PROJECT_VERSION}"
  SPAMGUV_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(spamguv_core PUBLIC PkgConfig::SLEPC PkgConfig::PETSC MPI::MPI_CXX
  hdf5::hdf5 Eigen3::Eigen PkgConfig::MUPARSER ${QHULL_R_LIBRARY} spamguv_warnings)
target_include_directories(spamguv_core SYSTEM PRIVATE ${QHULL_INCLUDE_DIR})

add_executable(spamguv src/app/main.cpp)
target_link_libraries(spamguv PRIVATE spamguv_core)

if(SPAMGUV_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

add_custom_target(bench
  COMMAND ${CMAKE_SOURCE_DIR}/tools/bench.sh $<TARGET_FILE:spamguv>
  DEPENDS spamguv WORKING_DIRECTORY ${CMAKE_BINARY_DIR} USES_TERMINAL)
