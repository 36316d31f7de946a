#!/usr/bin/env bash
# Builds one project per use case and split of the real BLE AoA dataset (Girolami et al. 2023,
# doi:10.5281/zenodo.7759557, in ../shared/data/ble-aoa-girolami) and prints the held-out
# positioning accuracy of every calibration method against the nominal poses ("manual").
#
# Split a: runs 1-2 calibrate, runs 3-4 are test points; split b: the other way round.
# Anchor positions are known (fixed x y z); only the orientations are calibrated.
# Usage: scripts/real-data.sh [OUTDIR]   (default target/real-data; open a project with
#        cargo run --release -- target/real-data/uc1-a.ron)
# Environment: DATA (the data set directory, default ../shared/data/ble-aoa-girolami),
#              BORESIGHT (a boresight binary to use instead of building one).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${DATA:-../shared/data/ble-aoa-girolami}
out=${1:-target/real-data}
mkdir -p "$out"
if [ -z "${BORESIGHT:-}" ]; then
  cargo build --release --quiet
  BORESIGHT=target/release/boresight
fi
run() { "$BORESIGHT" "$@"; }
for uc in uc1 uc2; do
  for split in a b; do
    if [ $split = a ]; then cal="1 2"; test="3 4"; else cal="3 4"; test="1 2"; fi
    project="$out/$uc-$split.ron"
    first=1
    for r in $cal; do
      files=(--points "$data/$uc-run$r-points.csv" --aoa "$data/$uc-run$r-aoa.csv"
             --visits "$data/$uc-run$r-visits.csv")
      if [ $first = 1 ]; then
        run import --sensors "$data/sensors-nominal.csv" --fix "x y z" \
          --name "$uc: runs ${cal/ /+} calibrate, runs ${test/ /+} test" "${files[@]}" --out "$project"
        first=0
      else
        run import --into "$project" "${files[@]}"
      fi
    done
    for r in $test; do
      run import --into "$project" --role test --points "$data/$uc-run$r-points.csv" \
        --aoa "$data/$uc-run$r-aoa.csv" --visits "$data/$uc-run$r-visits.csv"
    done
    echo "== $project, tag height known (1.10 m)"
    run evaluate "$project" --height 1.1
    echo "== $project, 3D"
    run evaluate "$project"
    echo
  done
done
