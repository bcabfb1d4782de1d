#!/usr/bin/env bash
# Large-DEM benchmark: a SIZE^2 Float32 GeoTIFF (20000^2 = 1.6 GB by
# default) is written, imported into a terrain cache (streamed) and
# traversed by a moving query point with a 256 MB tile budget. Each phase
# runs in its own process and prints one JSON line with its peak RSS.
#   tools/bench/terrain_large.sh [SIZE] [WORKDIR] [BUDGET_MB]
set -euo pipefail
cd "$(dirname "$0")/../.."
size=${1:-20000}
work=${2:-$(mktemp -d /tmp/selene-terrain-bench.XXXXXX)}
budget=${3:-256}
mkdir -p "$work"
trap 'rm -rf "$work/dem.tif" "$work/cache"' EXIT
build/selene bench terrain make --size "$size" --out "$work/dem.tif"
build/selene bench terrain import "$work/dem.tif" --out "$work/cache"
build/selene bench terrain traverse "$work/cache" --budget-mb "$budget"
