#!/bin/sh
# Installs what building and testing meshlift needs on a fresh Debian machine.
# Idempotent: skips apt entirely when everything is already there.
set -e
pkgs="make gcc clang libclang-rt-14-dev zlib1g-dev python3"
# The CLI's glTF import/export (cli/gltf_*.cpp): C++ on tinygltf, whose
# implementation uses nlohmann-json and stb.
gltf_pkgs="g++ libtinygltf-dev nlohmann-json3-dev libstb-dev"
missing=""
for p in $pkgs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
missing_gltf=""
for p in $gltf_pkgs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing_gltf="$missing_gltf $p"
done
if [ -n "$missing$missing_gltf" ]; then
  echo "setup: installing$missing$missing_gltf"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  [ -z "$missing" ] || DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
  [ -z "$missing_gltf" ] || DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing_gltf
fi
