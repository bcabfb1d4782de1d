#!/usr/bin/env bash
# The suite is self-contained: a clone of the repository, with nothing
# beside it, holds every data file the tests read. Clones SOURCE (its
# committed state) into an empty temporary folder, checks that no tracked
# file points outside the clone (../shared), runs the data-reading tests of
# the build against the clone's tests/data, and checks that a missing data
# file fails with its path named.
#   clone_check.sh SOURCE_DIR RUNTIME_TEST TERRAIN_TEST HMI_TEST
set -euo pipefail
src=$1 runtime_test=$2 terrain_test=$3 hmi_test=$4

if ! git -C "$src" rev-parse --git-dir >/dev/null 2>&1; then
  echo "SKIP: $src is not a git checkout (nothing to clone)"
  exit 77
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
git clone --quiet --no-hardlinks "$src" "$tmp/selene"
beside=$(ls -A "$tmp")
[[ "$beside" == selene ]] || { echo "FAIL: the clone's folder holds more than the clone: $beside"; exit 1; }

# nothing tracked reads outside the clone
outside=$(git -C "$tmp/selene" grep -l -I -E '\.\./shared|SELENE_SHARED_DIR' -- ':!tests/support/clone_check.sh' || true)
if [[ -n "$outside" ]]; then
  echo "FAIL: tracked files that point outside the clone:"
  echo "$outside"
  exit 1
fi

fail=0
run() {  # NAME BINARY FILTER: runs the tests against the clone's data; at least one must run
  local name=$1 bin=$2 filter=$3 out
  if ! out=$(SELENE_TEST_DATA_DIR="$tmp/selene/tests/data" "$bin" --gtest_filter="$filter" 2>&1); then
    echo "FAIL: $name against the clone's tests/data:"
    echo "$out" | tail -30
    fail=1
    return
  fi
  local n
  n=$(echo "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p')
  if [[ -z "$n" || "$n" -eq 0 ]]; then
    echo "FAIL: $name ran no test with filter $filter"
    fail=1
    return
  fi
  echo "ok: $name, $n tests on the clone's data"
}
run "DEM import" "$terrain_test" 'Dem.*'
run "ephemeris against NASA's table" "$runtime_test" 'Ephemeris.SubSolarAndSubEarthPointsMatchNasaSvs2020'
run "joystick recording" "$hmi_test" 'Evemu.ParsesTheRecordedPad:Evdev.RecordingReplaysThroughTheDevicePath'

# a data folder without the file: a failure that names it, not an empty read
mkdir "$tmp/empty"
out=$(SELENE_TEST_DATA_DIR="$tmp/empty" "$runtime_test" --gtest_filter='Ephemeris.SubSolarAndSubEarthPointsMatchNasaSvs2020' 2>&1) && {
  echo "FAIL: the ephemeris test passed without its data file"
  fail=1
}
if ! grep -q "test data file missing: $tmp/empty/ephemeris/nasa_svs_mooninfo_2020.txt" <<<"$out"; then
  echo "FAIL: a missing data file is not named in the failure:"
  echo "$out" | tail -20
  fail=1
else
  echo "ok: a missing data file fails naming $tmp/empty/ephemeris/nasa_svs_mooninfo_2020.txt"
fi
exit $fail
