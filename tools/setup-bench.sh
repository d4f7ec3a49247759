#!/bin/sh
# Installs the Debian packages `make bench` needs on top of tools/setup.sh: the peer
# codecs' libraries (and Draco's command-line tools, for checking the peer program by
# hand), the compressors, a C++ compiler, Python with matplotlib for the plots, and
# GNU time for peak RSS. Idempotent: skips apt entirely when everything is present.
set -e
pkgs="g++ libdraco-dev draco libmeshoptimizer-dev libzstd-dev liblzma-dev python3 python3-matplotlib time"
missing=""
for p in $pkgs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "setup-bench: installing$missing"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
fi
