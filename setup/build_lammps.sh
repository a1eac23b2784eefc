#!/usr/bin/env bash
# Fetch LAMMPS's source from Debian, verify it, keep only the styles the project uses
# (setup/lammps_styles.py), add Brake's law (contact_law/lammps/ and the arithmetic it shares with the
# YADE plugin, contact_law/brake_law.hpp), build lmp with the GRANULAR package and MPI only, install
# it into the cache.
#   usage: build_lammps.sh CACHE_DIR LAW_DIR LAW_HEADER     (CACHE_DIR/lammps-VERSION/{src,build,install})
# Idempotent: an install whose stamp matches this configuration and the law's sources is left alone;
# a changed law recompiles only its own files (ccache keeps the rest).
set -euo pipefail
usage="usage: build_lammps.sh CACHE_DIR LAW_DIR LAW_HEADER"
cache=$(realpath -m "${1:?$usage}")
law=${2:?$usage}
law_header=${3:?$usage}
version=20250204
debian_version=20250204+dfsg.1-2
sha256=3671165bd52fad36734e0a9136c5bc5ecb225e03988f8c89aa13366a8b53b1c7
tarball=lammps_${version}+dfsg.1.orig.tar.xz
# what the project uses: granular pair and walls, MPI, text output; no images, movies, tools, OpenMP
cmake_options=(-DCMAKE_BUILD_TYPE=Release -DBUILD_MPI=yes -DBUILD_OMP=no -DPKG_GRANULAR=yes
               -DWITH_JPEG=no -DWITH_PNG=no -DWITH_FFMPEG=no -DBUILD_TOOLS=no)

root=$cache/lammps-$version
stamp=$root/install/.setup-complete
law_files=("$law"/*.h "$law"/*.cpp "$law_header")
chooser=$(dirname "$0")/lammps_styles.py
styles=$(sha256sum "$chooser" | cut -d' ' -f1)
config="version=$version sha256=$sha256 options=${cmake_options[*]} styles=$styles law=$(cat "${law_files[@]}" | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$config" ]; then
    echo "setup: LAMMPS $version (with Brake's law) already built in $root/install"
    exit 0
fi
mkdir -p "$root"

# 1. the source: Debian trixie's orig tarball, verified (setup/fetch_debian_source.sh)
"$(dirname "$0")/fetch_debian_source.sh" lammps "$debian_version" "$tarball" "$sha256" "$root"

# the tree as unpacked, less the styles the project does not use: a changed choice unpacks it again
if [ ! -f "$root/src/.unpacked-$sha256-$styles" ]; then
    echo "setup: unpacking $tarball"
    rm -rf "$root/src" && mkdir -p "$root/src"
    tar -xJf "$root/$tarball" -C "$root/src" --strip-components=1 --exclude='*/doc' --exclude='*/examples' \
        --exclude='*/potentials' --exclude='*/bench' --exclude='*/unittest'
    cp "${law_files[@]}" "$root/src/src/GRANULAR/"  # first, so that what the law includes is kept
    /usr/bin/python3 "$chooser" "$root/src/src" > "$root/src/unused-styles.txt"
    (cd "$root/src/src" && xargs rm -f < "$root/src/unused-styles.txt")
    touch "$root/src/.unpacked-$sha256-$styles"
fi

# 2. the law joins the GRANULAR package's sources (its style headers register it; its shared header
#    goes beside them, where its #include finds it), then configure
#    (which finds the package's files) and build. Debian's compilers and MPI first on PATH.
cp "${law_files[@]}" "$root/src/src/GRANULAR/"
export PATH=/usr/sbin:/usr/bin:/sbin:/bin
export CCACHE_DIR=$cache/ccache CCACHE_MAXSIZE=5G CCACHE_BASEDIR=$root
jobs=${JOBS:-$(nproc)}
echo "setup: building LAMMPS $version with $jobs jobs (logs in $root/build)"
mkdir -p "$root/build"
cmake -S "$root/src/cmake" -B "$root/build" -DCMAKE_CXX_COMPILER_LAUNCHER=ccache "${cmake_options[@]}" \
      > "$root/build/configure.log" 2>&1 \
    || { tail -40 "$root/build/configure.log" >&2; echo "setup: ERROR: LAMMPS configure failed" >&2; exit 1; }
start=$(date +%s)
make -C "$root/build" -j"$jobs" lmp > "$root/build/build.log" 2>&1 \
    || { grep -B2 -A12 -m3 'error' "$root/build/build.log" >&2 || tail -40 "$root/build/build.log" >&2
         echo "setup: ERROR: LAMMPS build failed (log: $root/build/build.log)" >&2; exit 1; }
mkdir -p "$root/install/bin"
cp "$root/build/lmp" "$root/install/bin/lmp.tmp" && mv "$root/install/bin/lmp.tmp" "$root/install/bin/lmp"
# the law is in: one granule, the brake sub-model and its fix, no step
check=$(mktemp -d)
printf '%s\n' "units si" "dimension 2" "boundary f f p" "atom_style sphere" "comm_modify vel yes" \
    "region box block -1 1 -1 1 -0.1 0.1" "create_box 1 box" "create_atoms 1 single 0 0 0 units box" \
    "pair_style granular" "pair_coeff * * brake 1e11 0.3 6e8 2 1e9 damping mass_velocity tangential linear_nohistory 0 0" \
    "fix b all brake/contacts" "run 0" > "$check/in.check"
(cd "$check" && "$root/install/bin/lmp" -in in.check -log none -screen none) \
    || { echo "setup: ERROR: the built lmp does not run Brake's law (pair granular brake, fix brake/contacts)" >&2; exit 1; }
rm -rf "$check"
echo "setup: LAMMPS built and installed in $(( $(date +%s) - start )) s"
echo "$config" > "$stamp"
