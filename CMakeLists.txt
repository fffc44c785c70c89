# maglev-ode: vehicle dynamics and ride comfort of superconducting (EDS) maglev trains on ODE.
cmake_minimum_required(VERSION 3.18)
project(maglev VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MG_BUILD_RENDER "Build the OSMesa renderer (render/)" ON)
option(MG_BUILD_TESTS "Build the tests" ON)
option(MG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MG_WERROR "Treat warnings as errors" OFF)

find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
pkg_get_variable(ODE_PRECISION ode precision)
if(NOT ODE_PRECISION STREQUAL "dDOUBLE")
  message(FATAL_ERROR "maglev needs a double-precision ODE (pkg-config says precision=${ODE_PRECISION})")
endif()
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
pkg_check_modules(FFTW REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
find_package(OpenMP COMPONENTS C)

# Warnings and sanitizers for every target of this project (never -ffast-math).
add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter -Wno-format-truncation)
if(MG_WERROR)
  add_compile_options(-Werror)
endif()
if(MG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Area libraries (each directory's CMakeLists.txt defines one), combined into `maglev`:
#   mg_base (engine/base.c), mg_electromag, mg_bodies, mg_signal, mg_engine, mg_render.
# Common settings for every area library: public headers, double-precision ODE, version.
function(mg_area_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PUBLIC dDOUBLE MG_VERSION="${PROJECT_VERSION}")
  target_link_libraries(${name} PUBLIC PkgConfig::ODE m)
endfunction()

add_library(maglev INTERFACE)
add_subdirectory(electromag)
add_subdirectory(bodies)
add_subdirectory(engine)
if(MG_BUILD_RENDER)
  add_subdirectory(render)
endif()
add_subdirectory(tools)
add_subdirectory(bench)
add_subdirectory(examples)

if(MG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
