#!/usr/bin/env bash
# Installs the elgen build in $1 into a prefix under $2, then configures, builds and runs the
# external project in $3 against it, compiled and linked with the flags $4 (the sanitizer build's:
# its installed runtime library needs them; empty otherwise). In three stages ($5), three tests
# each using the build of the one before: "project" (install, configure, a model and the program
# that embeds it), "readme" (the README's embedding example as written) and "simulator" (the
# rest: the simulator and the worksheet).
set -euo pipefail
build=$1 work=$2 source=$3 flags=${4:-} stage=${5:-project}
if [ "$stage" = readme ]; then
  cmake --build "$work/build" -j 2 --target my_program >/dev/null
  "$work/build/my_program" > "$work/readme/output.txt"
  test "$(tail -1 "$work/readme/output.txt" | cut -d' ' -f1)" = "2"
  exit 0
fi
if [ "$stage" = simulator ]; then
  cmake --build "$work/build" -j 2 >/dev/null
  "$work/build/user_simulator" --list | grep -q '^user_pendulum'
  "$work/build/user_simulator" user_pendulum --t-end 1 --output "$work/trajectory.csv" 2>/dev/null
  test "$(tail -1 "$work/trajectory.csv" | cut -d, -f1)" = "1"
  # A model file at run time through the installed simulator: generated, compiled and cached.
  XDG_CACHE_HOME="$work/cache" "$work/build/user_simulator" "$source/user_pendulum.toml" --t-end 1 \
    --output "$work/by_path.csv" 2>/dev/null
  cmp "$work/by_path.csv" "$work/trajectory.csv"
  exit 0
fi
rm -rf "$work"
# The README's embedding example, as written, with my_model a copy of the user's pendulum.
mkdir -p "$work/readme"
awk '/^```cpp$/ {inside = 1; next} /^```$/ {inside = 0} inside' "$source/../../README.md" > "$work/readme/my_program.cpp"
grep -q "int main" "$work/readme/my_program.cpp"
sed 's/^name = "user_pendulum"/name = "my_model"/' "$source/user_pendulum.toml" > "$work/readme/my_model.toml"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$source" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release \
      -DREADME_EXAMPLE_DIR="$work/readme" -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" >/dev/null
cmake --build "$work/build" -j 2 --target pendulum_user >/dev/null
"$work/build/pendulum_user"
