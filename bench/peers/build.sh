#!/bin/sh
# Builds the peer programs into B/bench/peers/ (B defaults to build), against
# Debian's libdraco, libmeshoptimizer, libzstd and liblzma, and the CLI's objects in
# B/cli (sequence reader, metrics) with B/libmeshlift.a (which the reader needs for
# .mlf input). Run `make all` first. Warnings are shown; there should be none.
set -e
B=${1:-build}
O="$B/bench/peers"
mkdir -p "$O"
CFLAGS="-std=c99 -O2 -g -Wall -Wextra -pedantic -D_POSIX_C_SOURCE=200809L -Icli -Ilib/include -Ibench/peers"
CXXFLAGS="-std=c++17 -O2 -g -Wall -Wextra -Icli -Ilib/include -Ibench/peers"
CLI_OBJ=$(ls "$B"/cli/*.o | grep -v '/main\.o$')
for f in peer_common quant compress tri_code delta_layout varint jacobi pca pca_stream pca_model \
         delta_peer meshopt_peer pca_peer; do
  gcc $CFLAGS -c "bench/peers/$f.c" -o "$O/$f.o"
done
g++ $CXXFLAGS -c bench/peers/draco_peer.cpp -o "$O/draco_peer.o"
# the CLI objects include the glTF reader (C++ on Debian's tinygltf)
LIBS="$B/libmeshlift.a -lz -lm -ltinygltf -lstdc++"
gcc -o "$O/delta_peer" "$O/delta_peer.o" "$O/peer_common.o" "$O/quant.o" "$O/compress.o" "$O/tri_code.o" \
    "$O/delta_layout.o" $CLI_OBJ $LIBS -lzstd -llzma
# meshoptimizer is C++ inside: link with g++
g++ -o "$O/meshopt_peer" "$O/meshopt_peer.o" "$O/peer_common.o" "$O/quant.o" "$O/compress.o" \
    "$O/delta_layout.o" $CLI_OBJ $LIBS -lmeshoptimizer -lzstd -llzma
gcc -o "$O/pca_peer" "$O/pca_peer.o" "$O/peer_common.o" "$O/compress.o" "$O/tri_code.o" "$O/varint.o" \
    "$O/jacobi.o" "$O/pca.o" "$O/pca_stream.o" "$O/pca_model.o" $CLI_OBJ $LIBS -lzstd -llzma
g++ -o "$O/draco_peer" "$O/draco_peer.o" "$O/peer_common.o" $CLI_OBJ $LIBS -ldraco
