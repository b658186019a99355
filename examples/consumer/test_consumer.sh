#!/usr/bin/env bash
# ctest (label e2e): install the library from the build tree into a fresh
# prefix, then build and run examples/consumer against it twice: with
# CMake's find_package(imulab) and with pkg-config --cflags --libs imulab.
# CXXFLAGS and LDFLAGS, if set, reach both builds (a sanitized build's test sets them).
# Arguments: the build tree, the consumer's source directory, a scratch dir.
set -euo pipefail
build=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" --component imulab_dev > "$work/install.log"
test -f "$prefix/include/imulab/fusion/vqf.hpp"
test -f "$prefix/lib/cmake/imulab/imulabConfig.cmake"

cmake -S "$src" -B "$work/cmake-build" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/cmake-build" > "$work/build.log"
"$work/cmake-build/vqf_on_emulator"

export PKG_CONFIG_PATH=$prefix/lib/pkgconfig
# shellcheck disable=SC2046  # the flags are words
c++ ${CXXFLAGS:-} -O1 "$src/main.cpp" -o "$work/vqf_pkgconfig" $(pkg-config --cflags --libs imulab) ${LDFLAGS:-}
"$work/vqf_pkgconfig"
echo "consumer: find_package and pkg-config builds ran"
