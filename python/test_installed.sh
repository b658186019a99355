#!/usr/bin/env bash
# ctest (label e2e): `cmake --install` the Python package into a fresh
# prefix, then run the whole pytest suite against that copy (not the build
# tree's), after checking that it is the one imported.
# Arguments: the build tree, the Python interpreter, the tests, a scratch dir.
set -euo pipefail
build=$1 python=$2 tests=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" --component imulab_python > "$work/install.log"
site=$(find "$prefix" -type d -name imulab -path '*dist-packages*' -printf '%h\n' | head -n1)
test -n "$site" || { echo "python_installed: no imulab package under $prefix" >&2; exit 1; }
export PYTHONPATH=$site PYTHONDONTWRITEBYTECODE=1
# Not from ctest's working directory (the build tree's python/, whose
# imulab/ would be imported first: Python puts the current directory on sys.path).
cd "$work"
where=$("$python" -c 'import imulab, os; print(os.path.realpath(imulab.__file__))')
case $where in
  "$(realpath "$site")"/*) ;;
  *) echo "python_installed: imported $where, not the installed copy under $site" >&2; exit 1 ;;
esac
"$python" -m pytest -q -p no:cacheprovider "$tests"
echo "python_installed: the suite passed against $where"
