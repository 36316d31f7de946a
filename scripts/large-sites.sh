#!/usr/bin/env bash
# Times the command line on large synthetic sites (issue 9) and prints each figure next to its
# yardstick measured in the same run: an older Boresight (BASELINE), pandas/polars read_csv of
# the same CSV (when Python has them), and the target of the issue.
#
#   site200   boresight simulate site --sensors 200 --points 30 --samples 100   (600 000 samples)
#   big       boresight simulate site --sensors 200 --points 50 --samples 1000 --csv-dir
#             (10 000 000 samples, aoa.csv of about 335 MB)
#
# Usage: scripts/large-sites.sh [WORKDIR]   (default target/large-sites; needs ~1.5 GB free)
# Environment: BORESIGHT  the binary to time (default: cargo build --release, then
#                         target/release/boresight)
#              BASELINE   an older boresight binary to time the same way (optional)
#              BASELINE_BIG=1  also time BASELINE's import of the 10 M-sample CSV (slow: minutes
#                         and gigabytes with the reader before issue 9)
#              PYTHON     a python3 with pandas and/or polars (default: python3)
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-target/large-sites}
mkdir -p "$work"
if [ -z "${BORESIGHT:-}" ]; then
  cargo build --release --quiet
  BORESIGHT=target/release/boresight
fi
PYTHON=${PYTHON:-python3}
[ -x /usr/bin/time ] || { echo "needs GNU time (/usr/bin/time; apt-get install time)" >&2; exit 1; }

# timed NAME CMD...: runs CMD, records wall seconds and peak RSS (MB) as $NAME_s / $NAME_mb.
timed() {
  local name=$1; shift
  /usr/bin/time -f '%e %M' -o "$work/.time" "$@" > "$work/.out" 2> "$work/.err" || {
    echo "failed: $*" >&2; cat "$work/.err" >&2; exit 1; }
  read -r secs kb < <(tail -n 1 "$work/.time")
  printf -v "${name}_s" '%s' "$secs"
  printf -v "${name}_mb" '%s' "$((kb / 1024))"
}
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.1f", a / b; else printf "-" }'; }
row() { printf '%-44s %9s s %7s MB   %s\n' "$1" "$2" "$3" "$4"; }

echo "== generating the sites"
"$BORESIGHT" simulate site --sensors 200 --points 30 --samples 100 --out "$work/site200.ron"
if [ ! -s "$work/big/aoa.csv" ]; then
  "$BORESIGHT" simulate site --sensors 200 --points 50 --samples 1000 --csv-dir "$work/big"
fi
ls -l "$work/site200.ron" "$work/big/aoa.csv" | awk '{ printf "  %-40s %8.1f MB\n", $9, $5 / 1e6 }'

echo "== 600 000-sample project"
timed open_solve "$BORESIGHT" calibrate "$work/site200.ron"
cp "$work/site200.ron" "$work/site200-save.ron"
timed open_solve_save "$BORESIGHT" calibrate "$work/site200-save.ron" --save
save_s=$(awk -v a="$open_solve_save_s" -v b="$open_solve_s" 'BEGIN { d = a - b; printf "%.2f", d < 0 ? 0 : d }')
row "open + solve (calibrate)" "$open_solve_s" "$open_solve_mb" "target < 0.5 s"
row "open + solve + save (calibrate --save)" "$open_solve_save_s" "$open_solve_save_mb" "save alone ~ $save_s s, target < 0.5 s"
if [ -n "${BASELINE:-}" ]; then
  "$BASELINE" simulate site --sensors 200 --points 30 --samples 100 --out "$work/site200-base.ron"
  timed base_open_solve "$BASELINE" calibrate "$work/site200-base.ron"
  cp "$work/site200-base.ron" "$work/site200-base-save.ron"
  timed base_open_solve_save "$BASELINE" calibrate "$work/site200-base-save.ron" --save
  row "  baseline: open + solve" "$base_open_solve_s" "$base_open_solve_mb" \
    "now $(ratio "$base_open_solve_s" "$open_solve_s")x faster"
  row "  baseline: open + solve + save" "$base_open_solve_save_s" "$base_open_solve_save_mb" \
    "now $(ratio "$base_open_solve_save_s" "$open_solve_save_s")x faster"
  ls -l "$work/site200-base.ron" "$work/site200.ron" | awk '{ printf "  %-40s %8.1f MB\n", $9, $5 / 1e6 }'
fi

echo "== 10 000 000-sample CSV import"
big=$work/big
rm -f "$work/big.ron"
timed import "$BORESIGHT" import --points "$big/points.csv" --sensors "$big/sensors.csv" \
  --aoa "$big/aoa.csv" --out "$work/big.ron"
row "import aoa.csv -> big.ron (a new file)" "$import_s" "$import_mb" "target: >= 3x faster than pandas, < 1024 MB"
# Replacing an existing 217 MB file also pays for the file system releasing the old one.
timed import_again "$BORESIGHT" import --points "$big/points.csv" --sensors "$big/sensors.csv" \
  --aoa "$big/aoa.csv" --out "$work/big.ron"
row "  the same, replacing the existing big.ron" "$import_again_s" "$import_again_mb" ""
# Reading alone, as pandas does: the same import with --dry-run (read, check, write nothing).
timed read_only "$BORESIGHT" import --points "$big/points.csv" --sensors "$big/sensors.csv" \
  --aoa "$big/aoa.csv" --dry-run
row "  the same, --dry-run (read and check only)" "$read_only_s" "$read_only_mb" ""
for lib in pandas polars; do
  if "$PYTHON" -c "import $lib" 2>/dev/null; then
    code="import time, $lib as m; t = time.perf_counter(); f = m.read_csv('$big/aoa.csv'); print(len(f))"
    timed "py_$lib" "$PYTHON" -c "$code"
    v="py_${lib}_s"; m="py_${lib}_mb"
    row "  $lib read_csv of the same file" "${!v}" "${!m}" \
      "import is $(ratio "${!v}" "$import_s")x faster; reading alone $(ratio "${!v}" "$read_only_s")x"
  else
    echo "  ($lib not available to $PYTHON: skipped)"
  fi
done
if [ -n "${BASELINE:-}" ] && [ "${BASELINE_BIG:-0}" = 1 ]; then
  rm -f "$work/big-base.ron"
  timed base_import "$BASELINE" import --points "$big/points.csv" --sensors "$big/sensors.csv" \
    --aoa "$big/aoa.csv" --out "$work/big-base.ron"
  row "  baseline: import" "$base_import_s" "$base_import_mb" "now $(ratio "$base_import_s" "$import_s")x faster"
fi
ls -l "$work/big.ron" | awk '{ printf "  %-40s %8.1f MB\n", $9, $5 / 1e6 }'

echo "== 10 000 000-sample project"
timed big_open_solve "$BORESIGHT" calibrate "$work/big.ron"
row "open + solve (calibrate big.ron)" "$big_open_solve_s" "$big_open_solve_mb" "target: open < 5 s"
