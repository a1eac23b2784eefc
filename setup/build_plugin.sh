#!/usr/bin/env bash
# Compile a library of YADE classes out of YADE's tree (the contact law, the impact's engines), with
# the defines, flags and include paths that YADE's own build generated for pkg_dem (they fix class
# layouts: YADE_OPENMP, YADE_REAL_BIT, EIGEN_DONT_*), so the classes match the ones YADE was built with.
#   usage: build_plugin.sh YADE_BUILD_DIR OUTPUT.so SOURCE.cpp... [INCLUDE_DIR...]
# Several sources are compiled as one translation unit (a unity file beside OUTPUT), so that YADE's
# headers and their serialisation code are compiled once, not once per source: the project's six
# sources took 324 s of compiler time one by one, 125 s as the two libraries the Makefile builds.
set -euo pipefail
usage="usage: build_plugin.sh YADE_BUILD_DIR OUTPUT.so SOURCE.cpp... [INCLUDE_DIR...]"
build=${1:?$usage}
out=${2:?$usage}
shift 2
sources=()
extra=()
for arg in "$@"; do
    case $arg in
        *.cpp) sources+=("$(realpath "$arg")") ;;
        *) extra+=(-I"$arg") ;;
    esac
done
[ ${#sources[@]} -gt 0 ] || { echo "build_plugin: no SOURCE.cpp; $usage" >&2; exit 2; }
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
mkdir -p "$(dirname "$out")"
src=${sources[0]}
if [ ${#sources[@]} -gt 1 ]; then
    src=${out%.so}-unity.cpp
    printf '#include "%s"\n' "${sources[@]}" > "$src.tmp.$$"
    mv "$src.tmp.$$" "$src"
fi
tmp=$out.tmp.$$
# shellcheck disable=SC2086  # the generated fields are whitespace-separated lists
ccache_launcher=$(command -v ccache || true)
$ccache_launcher /usr/bin/c++ $defines "${extra[@]}" $includes $cxxflags -shared -Wl,--as-needed \
    -Wl,-soname,"$(basename "$out")" -o "$tmp" "$src" $libs
mv "$tmp" "$out"
echo "build_plugin: built $out"
