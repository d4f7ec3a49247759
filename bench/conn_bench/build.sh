#!/bin/sh
# Builds bench/conn_bench into B/bench/conn_bench (B defaults to build): conn_size
# (meshlift's CONN sizes; against B/libmeshlift.a and the CLI's objects in B/cli for
# the OBJ reader) and draco_conn (Draco's edgebreaker connectivity, against Debian's
# libdraco-dev). Run `make all` first.
set -e
B=${1:-build}
O="$B/bench/conn_bench"
mkdir -p "$O"
CLI_OBJ=$(ls "$B"/cli/*.o | grep -v '/main\.o$')
gcc -std=c99 -O2 -g -Wall -Wextra -pedantic -D_POSIX_C_SOURCE=200809L -Ilib/include -Ilib/src -Icli \
    bench/conn_bench/conn_size.c $CLI_OBJ "$B/libmeshlift.a" -lz -lm -o "$O/conn_size"
g++ -std=c++17 -O2 -g -Wall -Wextra -I/usr/include/draco -Icli -Ilib/include \
    bench/conn_bench/draco_conn.cpp $CLI_OBJ "$B/libmeshlift.a" -ldraco -lz -lm -o "$O/draco_conn"
