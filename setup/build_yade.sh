#!/usr/bin/env bash
# Fetch YADE's source from Debian, verify it, build a minimal YADE with ccache, install it into the cache.
#   usage: build_yade.sh CACHE_DIR        (CACHE_DIR/yade-VERSION/{src,build,install} are created)
# Idempotent: an install whose stamp matches this script's configuration is left alone.
set -euo pipefail
cache=${1:?usage: build_yade.sh CACHE_DIR}
version=2025.2.0
debian_version=2025.2.0-1
sha256=42702372251bf5e8f07a364bdf30533a1318947e4db90435b1f89293dc029156
tarball=yade_${version}.orig.tar.bz2
# No boost::log: its headers are in every source, and YADE compiles each source that makes a logger
# of its own outside the unity batches; without it LOG_WARN and LOG_ERROR still print.
cmake_options=(-DDISABLE_ALL=ON -DENABLE_OPENMP=ON -DENABLE_LOGGER=OFF -DCMAKE_BUILD_TYPE=Release)
# How fast YADE builds, not what it is, so out of the stamp (a cache built without them is kept):
# - YADE's documented unity build, each target's sources compiled as one translation unit that
#   parses the Boost and Eigen headers once (batches of 18 took 944 s instead of 2,685 s on 2 cores;
#   one batch a target, which joins YADE's core's two, 0.70 of their compiler time);
# - YADE's Python modules and its preprocessing library at -O1 (setup/yade_light_targets.cmake);
# - ccache in depend mode (below): on a miss it compiles without preprocessing the source first.
# Each gave bitwise the same runs (docs/setup.md, Measured).
build_speed_options=(-DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=0
                     -DCMAKE_PROJECT_INCLUDE="$(cd "$(dirname "$0")" && pwd)/yade_light_targets.cmake")

# Only the plugins the project's scenes use (setup/yade_sources.py chooses them): part of what YADE
# is, so the chooser's hash is in the stamp.
chooser=$(dirname "$0")/yade_sources.py
root=$cache/yade-$version
stamp=$root/install/.setup-complete
config="version=$version sha256=$sha256 options=${cmake_options[*]} sources=$(sha256sum "$chooser" | cut -c1-16)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$config" ]; then
    echo "setup: YADE $version already built in $root/install"
    exit 0
fi
mkdir -p "$root"

# 1. the source: Debian trixie's orig tarball, verified (setup/fetch_debian_source.sh)
"$(dirname "$0")/fetch_debian_source.sh" yade "$debian_version" "$tarball" "$sha256" "$root"

rm -rf "$root/src"
mkdir -p "$root/src"
tar -xjf "$root/$tarball" -C "$root/src" --strip-components=1
pruned=$(/usr/bin/python3 "$chooser" "$root/src")
(cd "$root/src" && echo "$pruned" | xargs rm -f)
# the docstrings YADE adds at import name classes no longer built; the classes keep their own
printf 'from . import wrapper  # noqa: F401 (docstrings of unbuilt classes removed by build_yade.sh)\n' \
    > "$root/src/py/_extraDocs.py"

# 2. configure and build. Debian's python3 first on PATH: the default python3 here may be a pyenv one
#    without the Debian packages, and YADE's CMake would pick it.
export PATH=/usr/sbin:/usr/bin:/sbin:/bin
export CCACHE_DIR=$cache/ccache CCACHE_MAXSIZE=5G CCACHE_BASEDIR=$root CCACHE_DEPEND=1
jobs=${JOBS:-$(nproc)}
echo "setup: building YADE $version with $jobs jobs (about 4-10 min on 2 cores; logs in $root/build)"
mkdir -p "$root/build"
cmake -S "$root/src" -B "$root/build" -DCMAKE_INSTALL_PREFIX="$root/install" \
      -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
      "${cmake_options[@]}" "${build_speed_options[@]}" > "$root/build/configure.log" 2>&1 \
    || { tail -40 "$root/build/configure.log" >&2; echo "setup: ERROR: YADE configure failed" >&2; exit 1; }
start=$(date +%s)
make -C "$root/build" -j"$jobs" install > "$root/build/build.log" 2>&1 \
    || { tail -40 "$root/build/build.log" >&2; echo "setup: ERROR: YADE build failed" >&2; exit 1; }
echo "setup: YADE built and installed in $(( $(date +%s) - start )) s"
ccache -s 2>/dev/null | grep -Ei 'hits|misses' | head -3 || true
echo "$config" > "$stamp"
