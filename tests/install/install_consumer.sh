#!/usr/bin/env bash
# Installs the build tree into a scratch prefix and builds and runs a small project against it
# with find_package(hopnav) + target_link_libraries(consumer hopnav::rl).
# Usage: install_consumer.sh CMAKE BUILD_DIR CONSUMER_SOURCE_DIR
set -euo pipefail
cmake=$1 build=$2 source=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$cmake" --install "$build" --prefix "$dir/prefix" > "$dir/install.log"
[[ -x $dir/prefix/bin/hopnav ]]
[[ -f $dir/prefix/include/hopnav/rl/policy.hpp && -f $dir/prefix/include/hopnav/core/version.hpp &&
   -f $dir/prefix/include/hopnav/mesh/version.hpp ]]  # the forwarding header of the moved one
"$dir/prefix/bin/hopnav" --version
# The Python package, where the build has one: importable from the prefix's site path alone.
if module=$(find "$dir/prefix" -name "_hopnav*.so" | head -1) && [[ -n $module ]]; then
  site=$(dirname "$(dirname "$module")")
  [[ -f $site/hopnav/__init__.py && -f $site/hopnav/env.py && -f $site/hopnav/spaces.py ]]
  (cd "$dir" && PYTHONPATH=$site ${HOPNAV_PYTHON:-/usr/bin/python3} -c "import hopnav, sys; assert hopnav.__file__.startswith('$site'); print('python module', hopnav.__version__)")
fi
"$cmake" -S "$source" -B "$dir/consumer" -DCMAKE_PREFIX_PATH="$dir/prefix" -DCMAKE_BUILD_TYPE=Release > "$dir/configure.log" 2>&1 ||
  { cat "$dir/configure.log"; exit 1; }
"$cmake" --build "$dir/consumer" -j2 > "$dir/build.log" 2>&1 || { cat "$dir/build.log"; exit 1; }
"$dir/consumer/consumer"
echo "installed package: ok"
