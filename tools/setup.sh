#!/bin/sh
# Installs what building and testing meshlift needs on a fresh Debian machine.
# Idempotent: skips apt entirely when everything is already there.
set -e
# g++, libtinygltf-dev, nlohmann-json3-dev and libstb-dev: the CLI's glTF import/export (cli/gltf_*.cpp).
pkgs="make gcc clang libclang-rt-14-dev zlib1g-dev python3 g++ libtinygltf-dev nlohmann-json3-dev libstb-dev"
missing=""
for p in $pkgs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "setup: installing$missing"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
fi
