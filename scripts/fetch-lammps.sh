#!/usr/bin/env bash
# Fetch the LAMMPS 4 Feb 2025 source tree, checksum-verified, into a cache
# directory. The tree comes from Debian's source package (see
# ../shared/reference/sph-facts.md): a private apt state folder gets a deb-src
# entry that reuses the URIs of the system's own Debian entry, so no host name
# is written here.
#
# usage: fetch-lammps.sh DESTDIR      (DESTDIR/src/lammps.h exists afterwards)
set -euo pipefail

dest=${1:?usage: fetch-lammps.sh DESTDIR}
version=20250204+dfsg.1
debrev=2
suite=trixie
orig=lammps_${version}.orig.tar.xz
sha256=3671165bd52fad36734e0a9136c5bc5ecb225e03988f8c89aa13366a8b53b1c7

if [ -f "$dest/src/lammps.h" ] && [ -f "$dest/.sphgrid-verified" ]; then
  exit 0
fi

dl=${SPHGRID_CACHE:-$HOME/.cache/sphgrid}/download
mkdir -p "$dl"

if [ ! -f "$dl/$orig" ] || ! echo "$sha256  $dl/$orig" | sha256sum -c --quiet - 2>/dev/null; then
  # The URIs of the system's Debian entry (deb822 or one-line format).
  uri=""
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    uri=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources)
  fi
  if [ -z "$uri" ] && [ -f /etc/apt/sources.list ]; then
    uri=$(awk '$1=="deb" && $0 !~ /security/ {for(i=2;i<=NF;i++) if ($i ~ /^[a-z]+:\/\//) {print $i; exit}}' /etc/apt/sources.list)
  fi
  if [ -z "$uri" ]; then
    echo "fetch-lammps: no Debian apt entry found to fetch the LAMMPS source from." >&2
    echo "  Set LAMMPS_SOURCE_DIR to a LAMMPS 4 Feb 2025 source tree (the folder holding src/ and cmake/)." >&2
    exit 1
  fi
  state=$(mktemp -d)
  trap 'rm -rf "$state"' EXIT
  mkdir -p "$state/lists/partial" "$state/cache/archives/partial" "$state/etc"
  cat > "$state/etc/sources.list" <<SRC
deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $uri $suite main
SRC
  aptopts=(-o "Dir::Etc::SourceList=$state/etc/sources.list" -o "Dir::Etc::SourceParts=/nonexistent"
           -o "Dir::State::Lists=$state/lists" -o "Dir::Cache=$state/cache" -o "APT::Sandbox::User=root")
  echo "fetch-lammps: fetching $orig from Debian's source package lammps $version-$debrev ($suite)"
  # Only the upstream tarball is needed (the package's .dsc is not always served).
  url=""
  if apt-get "${aptopts[@]}" update -qq; then
    url=$(apt-get "${aptopts[@]}" source --print-uris -qq "lammps=$version-$debrev" |
          grep -o "'[^']*orig\.tar\.xz'" | tr -d "'" | head -n 1)
  fi
  if [ -z "$url" ] || ! curl -fsSL --retry 3 -o "$dl/$orig.part" "$url"; then
    echo "fetch-lammps: could not fetch the LAMMPS source package." >&2
    echo "  Set LAMMPS_SOURCE_DIR to a LAMMPS 4 Feb 2025 source tree (the folder holding src/ and cmake/)." >&2
    exit 1
  fi
  mv "$dl/$orig.part" "$dl/$orig"
fi

if ! echo "$sha256  $dl/$orig" | sha256sum -c --quiet -; then
  echo "fetch-lammps: checksum mismatch for $dl/$orig; delete it and retry." >&2
  exit 1
fi

rm -rf "$dest.tmp"
mkdir -p "$dest.tmp"
tar -xJf "$dl/$orig" -C "$dest.tmp" --strip-components=1
test -f "$dest.tmp/src/lammps.h"
rm -rf "$dest"
mv "$dest.tmp" "$dest"
echo "$sha256" > "$dest/.sphgrid-verified"
echo "fetch-lammps: LAMMPS source in $dest"
