#!/usr/bin/env bash
# Fetch a Debian trixie orig tarball into DIR and verify it; the SHA-256 decides, so a tarball
# placed there by hand is used offline and any other is refused.
#   usage: fetch_debian_source.sh PACKAGE DEBIAN_VERSION TARBALL SHA256 DIR
# apt runs with a configuration of its own (a deb-src line for trixie in a temporary folder), so the
# machine's sources stay untouched. The .dsc is not always served here and apt may exit non-zero:
# only the tarball counts.
set -euo pipefail
package=${1:?usage: fetch_debian_source.sh PACKAGE DEBIAN_VERSION TARBALL SHA256 DIR}
debian_version=${2:?}; tarball=${3:?}; sha256=${4:?}; dir=${5:?}
mkdir -p "$dir"
if [ ! -f "$dir/$tarball" ] || ! echo "$sha256  $dir/$tarball" | sha256sum -c --status; then
    rm -f "$dir/$tarball"
    apt_dir=$(mktemp -d)
    trap 'rm -rf "$apt_dir"' EXIT
    mkdir -p "$apt_dir/lists/partial"
    echo "deb-src http://deb.debian.org/debian trixie main" > "$apt_dir/sources.list"
    apt_opts=(-o Dir::Etc::SourceList="$apt_dir/sources.list" -o Dir::Etc::SourceParts=/dev/null
              -o Dir::State::Lists="$apt_dir/lists" -o APT::Sandbox::User=root)
    echo "setup: fetching $tarball from Debian's trixie source index"
    apt-get "${apt_opts[@]}" -qq update || true
    (cd "$apt_dir" && apt-get "${apt_opts[@]}" -qq source --download-only "$package=$debian_version" >/dev/null 2>&1 || true)
    # a later Debian revision ships the same orig tarball: try the current one too (the SHA-256 decides)
    [ -f "$apt_dir/$tarball" ] || (cd "$apt_dir" && apt-get "${apt_opts[@]}" -qq source --download-only "$package" >/dev/null 2>&1 || true)
    if [ ! -f "$apt_dir/$tarball" ]; then
        echo "setup: ERROR: could not download $tarball (deb-src trixie, $package=$debian_version)." >&2
        echo "       Is deb.debian.org reachable? Place the tarball at $dir/$tarball to build offline." >&2
        exit 1
    fi
    mv "$apt_dir/$tarball" "$dir/$tarball"
fi
if ! echo "$sha256  $dir/$tarball" | sha256sum -c --status; then
    echo "setup: ERROR: $dir/$tarball has SHA-256 $(sha256sum "$dir/$tarball" | cut -d' ' -f1)," >&2
    echo "       expected $sha256 (Debian's Sources index). Refusing to build from it." >&2
    exit 1
fi
echo "setup: $tarball verified (SHA-256 $sha256)"
