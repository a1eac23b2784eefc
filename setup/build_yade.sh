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
cmake_options=(-DDISABLE_ALL=ON -DENABLE_OPENMP=ON -DENABLE_LOGGER=ON -DCMAKE_BUILD_TYPE=Release)
# How fast YADE builds, not what it is: YADE's documented unity build (sources compiled in batches
# of 18, sharing the parse of the boost and Eigen headers) took 944 s instead of 2,685 s on 2 cores
# and gives bitwise the same runs and the same steps/s (README, "Set-up"), so it stays out of the
# stamp: a cache built without it is kept.
build_speed_options=(-DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=18)

root=$cache/yade-$version
stamp=$root/install/.setup-complete
config="version=$version sha256=$sha256 options=${cmake_options[*]}"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$config" ]; then
    echo "setup: YADE $version already built in $root/install"
    exit 0
fi
mkdir -p "$root"

# 1. the source: Debian's orig tarball of trixie, fetched with an apt configuration of its own so the
#    machine's sources stay untouched. The .dsc and Debian diff are not served here: apt exits non-zero,
#    so the tarball and its SHA-256 decide.
if [ ! -f "$root/$tarball" ] || ! echo "$sha256  $root/$tarball" | sha256sum -c --status; then
    rm -f "$root/$tarball"
    apt_dir=$(mktemp -d)
    trap 'rm -rf "$apt_dir"' EXIT
    mkdir -p "$apt_dir/lists/partial"
    echo "deb-src http://deb.debian.org/debian trixie main" > "$apt_dir/sources.list"
    apt_opts=(-o Dir::Etc::SourceList="$apt_dir/sources.list" -o Dir::Etc::SourceParts=/dev/null
              -o Dir::State::Lists="$apt_dir/lists" -o APT::Sandbox::User=root)
    echo "setup: fetching $tarball from Debian's trixie source index"
    apt-get "${apt_opts[@]}" -qq update || true
    (cd "$apt_dir" && apt-get "${apt_opts[@]}" -qq source --download-only "yade=$debian_version" >/dev/null 2>&1 || true)
    # a later Debian revision ships the same orig tarball: try the current one too (the SHA-256 decides)
    [ -f "$apt_dir/$tarball" ] || (cd "$apt_dir" && apt-get "${apt_opts[@]}" -qq source --download-only yade >/dev/null 2>&1 || true)
    if [ ! -f "$apt_dir/$tarball" ]; then
        echo "setup: ERROR: could not download $tarball (deb-src trixie, yade=$debian_version)." >&2
        echo "       Is deb.debian.org reachable? Place the tarball at $root/$tarball to build offline." >&2
        exit 1
    fi
    mv "$apt_dir/$tarball" "$root/$tarball"
fi
if ! echo "$sha256  $root/$tarball" | sha256sum -c --status; then
    echo "setup: ERROR: $root/$tarball has SHA-256 $(sha256sum "$root/$tarball" | cut -d' ' -f1)," >&2
    echo "       expected $sha256 (Debian's Sources index). Refusing to build from it." >&2
    exit 1
fi
echo "setup: $tarball verified (SHA-256 $sha256)"

rm -rf "$root/src"
mkdir -p "$root/src"
tar -xjf "$root/$tarball" -C "$root/src" --strip-components=1

# 2. configure and build. Debian's python3 first on PATH: the default python3 here may be a pyenv one
#    without the Debian packages, and YADE's CMake would pick it.
export PATH=/usr/sbin:/usr/bin:/sbin:/bin
export CCACHE_DIR=$cache/ccache CCACHE_MAXSIZE=5G CCACHE_BASEDIR=$root
jobs=${JOBS:-$(nproc)}
echo "setup: building YADE $version with $jobs jobs (about 16 min on 2 cores; logs in $root/build)"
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
