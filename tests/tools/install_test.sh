#!/usr/bin/env bash
# An installed Selene runs on its own: `cmake --install` into a temporary
# prefix, then, in a private mount namespace where an empty tmpfs covers the
# source tree (and the build), the installed bin/selene, started from an
# unrelated folder, drives the default scenario in batch and serves the
# console page from its share/selene while `selene drive` runs. Then: the
# binary names no data path of the checkout; a copy of it alone fails with
# a message naming SELENE_DATA_DIR, and runs with SELENE_DATA_DIR set; and
# `cpack` makes selene_<version>_<arch>.deb holding bin/selene, the data and
# Depends that name installed Debian packages, whose extracted /usr runs too.
#
#   install_test.sh BUILD_DIR SOURCE_DIR
#
# Hiding the source needs a mount namespace (root, or unprivileged user
# namespaces); where that is refused, the runs happen with the source in
# place and the test says so: the strings check and the lone copy still show
# that nothing is read through a compiled-in path.
set -euo pipefail

if [[ ${1:-} == --hidden ]]; then
  # inside the namespace: cover the checkout, then run what follows
  shift
  for d in "$@"; do mount -t tmpfs -o size=1m selene-hidden "$d"; done
  exec bash -c "$INSTALL_TEST_INNER"
fi

build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
[[ -x $build/selene ]] || { echo "FAIL: $build/selene is not built"; exit 1; }

work=$(mktemp -d /tmp/selene-install.XXXXXX)
drive_pid=
cleanup() {
  [[ -n $drive_pid ]] && kill "$drive_pid" 2>/dev/null || true
  [[ -n ${SELENE_KEEP_INSTALL_DIR:-} ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok: $*"; }
case $work/ in "$src"/* | "$build"/*) fail "the scratch folder $work is inside the checkout" ;; esac

# -- install ------------------------------------------------------------------
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >"$work/install.log" || { cat "$work/install.log"; fail "cmake --install"; }
[[ -x $prefix/bin/selene ]] || fail "no $prefix/bin/selene"
data=$prefix/share/selene
for f in hmi_bridge/web/index.html hmi_bridge/web/console.js hmi_bridge/web/console.css \
  hmi_bridge/config/console_rules.yaml hmi_bridge/config/teleop_xbox360.yaml vehicle/models/ler.yaml \
  vehicle/models/upr.yaml io/can/rules.yaml io/can/selene.dbc io/config/cyclonedds-loopback.xml \
  render/data/photometry.json terrain_cache/soils/reference_sets.json tools/scenarios/default.yaml \
  tools/scenarios/default_stops.csv tools/scenarios/sweeps/south_pole_power_mc.yaml; do
  [[ -f $data/$f && ! -L $data/$f ]] || fail "$data/$f is not installed as a file"
done
links=$(find "$prefix" -type l)
[[ -z $links ]] || fail "the install holds links (into the checkout?): $links"
ok "installed bin/selene and $(find "$data" -type f | wc -l) data files under share/selene"

# the binary names no path of the checkout but its own sources' file names
# (assertion locations, when the compiler saw absolute paths)
paths=$(strings -n 6 "$prefix/bin/selene" | grep -F -e "$src" -e "$build" | grep -Ev '\.(cc|h|hpp|c)$' || true)
[[ -z $paths ]] || fail "the binary holds paths of the checkout: $paths"
ok "the binary names no data path of $src or $build"

# -- run and drive with the checkout out of reach ----------------------------
hide=("$src")
case $build/ in "$src"/*) ;; *) hide+=("$build") ;; esac
mkdir "$work/elsewhere"
export SELENE_CACHE_DIR=$work/cache  # the synthetic terrain, generated afresh
unset SELENE_DATA_DIR
# shellcheck disable=SC2016  # expanded by the inner shell
INSTALL_TEST_INNER='
set -euo pipefail
cd "$work/elsewhere"
for d in $hidden; do [[ ! -e $d/CMakeLists.txt && ! -e $d/selene ]] || { echo "FAIL: $d is still visible"; exit 1; }; done
"$prefix/bin/selene" run "$data/tools/scenarios/default.yaml" --batch --duration 2 --out run >run.log 2>&1 ||
  { cat run.log; echo "FAIL: selene run of the installed default scenario"; exit 1; }
"$prefix/bin/selene" drive --duration 5 --port 0 --out drive >drive.log 2>&1 &
pid=$!
url=
for _ in $(seq 300); do
  url=$(sed -n "s/^console: //p" drive.log)
  [[ -n $url ]] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.1
done
[[ -n $url ]] || { cat drive.log; echo "FAIL: selene drive printed no console URL"; exit 1; }
curl -fsS -o index.html "$url" && curl -fsS -o console.js "${url}console.js" ||
  { echo "FAIL: fetching the console page from $url"; exit 1; }
code=$(curl -s -o /dev/null -w "%{http_code}" "${url}no-such-file.js")
wait $pid || { cat drive.log; echo "FAIL: selene drive exited non-zero"; exit 1; }
echo "$code" >missing_code
'
export INSTALL_TEST_INNER work prefix data
export hidden="${hide[*]}"
ns=()
if unshare -m --propagation private true 2>/dev/null; then
  ns=(unshare -m --propagation private)
elif unshare -r -m --propagation private true 2>/dev/null; then
  ns=(unshare -r -m --propagation private)  # as an ordinary user, in a user namespace of its own
fi
if ((${#ns[@]})); then
  "${ns[@]}" bash "$0" --hidden "${hide[@]}" || fail "the installed binary with the checkout hidden (above)"
  ok "ran with ${hide[*]} covered by an empty tmpfs, from $work/elsewhere"
else
  echo "NOTE: no mount namespace here (unshare -m and -rm refused): the checkout stays visible for these runs"
  export hidden=
  bash -c "$INSTALL_TEST_INNER" || fail "the installed binary (above)"
fi
el=$work/elsewhere
grep -q "scenario 'default' from $data/tools/scenarios/default.yaml" "$el/run.log" || fail "run.log does not name the installed scenario"
grep -Eq '"distance_m": [0-9.]*[1-9]' "$el/run/report.json" || fail "the batch run did not move: $(grep distance_m "$el/run/report.json")"
grep -Eq '"sim_time_s": 2(\.0*)?,' "$el/run/report.json" || fail "the batch run's sim_time_s is not 2"
ok "selene run of the installed default scenario: 2 s simulated, $(grep -o '"distance_m": [0-9.]*' "$el/run/report.json")"
grep -q "scenario 'default' from $data/tools/scenarios/default.yaml" "$el/drive.log" ||
  fail "selene drive did not take the installed default scenario: $(head -3 "$el/drive.log")"
cmp -s "$el/index.html" "$data/hmi_bridge/web/index.html" || fail "the console's / is not the installed index.html"
cmp -s "$el/console.js" "$data/hmi_bridge/web/console.js" || fail "the console's console.js is not the installed one"
[[ $(cat "$el/missing_code") == 404 ]] || fail "a missing console file answered $(cat "$el/missing_code"), not 404"
grep -Eq '"sim_time_s": 5(\.0*)?,' "$el/drive/report.json" || fail "selene drive's report has no 5 s"
ok "selene drive served index.html and console.js as installed, ran its 5 s and wrote its report"

# -- the binary alone, and SELENE_DATA_DIR --------------------------------------
mkdir "$work/alone" "$work/empty"
cp "$prefix/bin/selene" "$work/alone/"
out=$(cd "$work/elsewhere" && "$work/alone/selene" drive --duration 1 --port 0 2>&1) && fail "a lone binary drove: $out"
grep -q "Selene's data folder (for tools/scenarios/default.yaml) not found.*set SELENE_DATA_DIR" <<<"$out" ||
  fail "a lone binary's error does not say what to do: $out"
out=$(cd "$work/elsewhere" && SELENE_DATA_DIR=$work/empty "$work/alone/selene" drive --duration 1 --port 0 2>&1) &&
  fail "an empty SELENE_DATA_DIR drove: $out"
grep -q "$work/empty/tools/scenarios/default.yaml: missing from Selene's data folder $work/empty (SELENE_DATA_DIR)" <<<"$out" ||
  fail "an empty SELENE_DATA_DIR's error does not name the file: $out"
(cd "$work/elsewhere" && SELENE_DATA_DIR=$data "$work/alone/selene" run "$data/tools/scenarios/default.yaml" \
  --batch --duration 0.5 --out alone-run >alone.log 2>&1) || { cat "$work/elsewhere/alone.log"; fail "SELENE_DATA_DIR=$data"; }
"$prefix/bin/selene" --help | grep -q 'SELENE_DATA_DIR' || fail "selene --help does not say where the data is found"
ok "a lone binary fails naming SELENE_DATA_DIR; with SELENE_DATA_DIR=$data it runs; --help names it"

# -- the Debian package ---------------------------------------------------------
cpack --config "$build/CPackConfig.cmake" -B "$work/pkg" >"$work/cpack.log" 2>&1 || { cat "$work/cpack.log"; fail "cpack"; }
debs=("$work"/pkg/selene_*.deb)
[[ ${#debs[@]} -eq 1 && -f ${debs[0]} ]] || fail "cpack made no single selene_*.deb: $(ls "$work/pkg")"
deb=${debs[0]}
version=$(sed -n 's/^project(selene VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")
[[ $(dpkg-deb -f "$deb" Package) == selene ]] || fail "the package is not named selene"
[[ $(dpkg-deb -f "$deb" Version) == "$version" ]] || fail "the package's version is not the project's $version"
depends=$(dpkg-deb -f "$deb" Depends)
names=" $(sed 's/([^)]*)//g; s/[,|]/ /g' <<<"$depends" | tr -s ' ') "
for p in libc6 libstdc++6 libbullet3.24 libddsc0debian libgdal32 libopencv-core406 libegl1 libopengl0 libegl-mesa0 \
  libgl1-mesa-dri libyaml-cpp0.7; do
  [[ $names == *" $p "* ]] || fail "Depends lacks $p: $depends"
done
# every dependency is a real Debian package: the binary runs here, so each
# is installed, or provided by an installed one (libspdlog1.10 provides
# libspdlog1.10-fmt9, the name its shlibs file gives)
here=" $(dpkg-query -W -f='${db:Status-Abbrev}|${Package}, ${Provides}\n' | sed -n 's/^ii *|//p' |
  sed 's/([^)]*)//g; s/,/ /g' | tr -s ' \n' '  ') "
for p in $names; do
  [[ $here == *" $p "* ]] || fail "Depends names $p, which no installed package is or provides"
done
contents=$(dpkg-deb -c "$deb")
for f in usr/bin/selene usr/share/selene/tools/scenarios/default.yaml usr/share/selene/hmi_bridge/web/index.html \
  usr/share/selene/vehicle/models/ler.yaml usr/share/selene/io/can/selene.dbc usr/share/doc/selene/LICENSE; do
  grep -q " \./$f$" <<<"$contents" || fail "the package lacks /$f"
done
mkdir "$work/deb-root"
dpkg-deb -x "$deb" "$work/deb-root"
(cd "$work/elsewhere" && "$work/deb-root/usr/bin/selene" run "$work/deb-root/usr/share/selene/tools/scenarios/default.yaml" \
  --batch --duration 0.5 --out deb-run >deb.log 2>&1) || { cat "$work/elsewhere/deb.log"; fail "the package's /usr/bin/selene"; }
ok "$(basename "$deb"): $(stat -c %s "$deb") bytes, $(grep -c . <<<"$contents") entries, Depends: $depends"
ok "the package's usr/bin/selene, extracted, runs the default scenario from its usr/share/selene"
