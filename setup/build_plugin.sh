#!/usr/bin/env bash
# Compile the contact-law plugin out of YADE's tree, with the defines, flags and include paths that
# YADE's own build generated for pkg_dem (they fix class layouts: YADE_OPENMP, YADE_REAL_BIT, EIGEN_DONT_*),
# so the plugin's classes match the ones YADE was built with.
#   usage: build_plugin.sh YADE_BUILD_DIR OUTPUT.so SOURCE.cpp [INCLUDE_DIR...]
set -euo pipefail
build=${1:?usage: build_plugin.sh YADE_BUILD_DIR OUTPUT.so SOURCE.cpp [INCLUDE_DIR...]}
out=${2:?output}
src=${3:?source}
shift 3
flags=$build/CMakeFiles/pkg_dem.dir/flags.make
link=$build/CMakeFiles/pkg_dem.dir/link.txt
for f in "$flags" "$link"; do
    [ -f "$f" ] || { echo "build_plugin: $f is missing; run 'make setup' to build YADE first" >&2; exit 1; }
done
field() { sed -n "s/^$1 = //p" "$flags"; }
defines=$(field CXX_DEFINES | sed 's/-Dpkg_dem_EXPORTS//')
includes=$(field CXX_INCLUDES)
cxxflags=$(field CXX_FLAGS)
# the libraries pkg_dem links (boost); YADE's own symbols resolve when YADE loads the plugins
libs=$(tr ' ' '\n' < "$link" | grep -E '^(/.*\.so|-l.*)$' | sort -u | tr '\n' ' ')
extra=()
for dir in "$@"; do extra+=(-I"$dir"); done
mkdir -p "$(dirname "$out")"
tmp=$out.tmp.$$
# shellcheck disable=SC2086  # the generated fields are whitespace-separated lists
ccache_launcher=$(command -v ccache || true)
$ccache_launcher /usr/bin/c++ $defines "${extra[@]}" $includes $cxxflags -shared -Wl,--as-needed \
    -Wl,-soname,"$(basename "$out")" -o "$tmp" "$src" $libs
mv "$tmp" "$out"
echo "build_plugin: built $out"
