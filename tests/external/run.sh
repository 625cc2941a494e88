#!/usr/bin/env bash
# Installs the elgen build in $1 into a prefix under $2, then configures, builds and runs the
# external project in $3 against it.
set -euo pipefail
build=$1 work=$2 source=$3
rm -rf "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$source" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" -j 2 >/dev/null
"$work/build/pendulum_user"
"$work/build/user_simulator" --list | grep -q '^user_pendulum'
"$work/build/user_simulator" user_pendulum --t-end 1 --output "$work/trajectory.csv" 2>/dev/null
test "$(tail -1 "$work/trajectory.csv" | cut -d, -f1)" = "1"
