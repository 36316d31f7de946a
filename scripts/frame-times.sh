#!/usr/bin/env bash
# Frame times of the real app on the 200-sensor site, under Xvfb: how long each frame's app
# code takes (App::logic + App::ui, from `boresight --frame-log`), while idle, while editing,
# while saving (Ctrl+S) and while the recovery file is written (autosave, every 10 s).
#
# Builds with `cargo build` (the dev profile: the app's own code unoptimised, dependencies at
# opt-level 2, as Cargo.toml sets) — so the numbers are upper bounds of a release build's —
# unless BORESIGHT names a binary to run (e.g. BORESIGHT=target/release/boresight).
# Needs Xvfb, xdotool and ImageMagick (`apt-get install -y xvfb xauth xdotool imagemagick
# mesa-vulkan-drivers`); prints the longest frame and the 99th percentile, with and without a
# file job in flight. SHOT=path.png takes a screenshot right after the Ctrl+S.
set -euo pipefail
cd "$(dirname "$0")/.."

for tool in Xvfb xdotool import; do
    if ! command -v "$tool" >/dev/null; then
        echo "frame-times: $tool is missing: apt-get install -y xvfb xauth xdotool imagemagick mesa-vulkan-drivers" >&2
        exit 2
    fi
done

if [ -n "${BORESIGHT:-}" ]; then
    BIN=$BORESIGHT
else
    cargo build --quiet
    BIN=target/debug/boresight
fi
WORK=$(mktemp -d /tmp/boresight-frame-times.XXXXXX)
SITE=$WORK/big.ron
LOG=$WORK/frames.csv
DISP=${FRAME_TIMES_DISPLAY:-:77}

"$BIN" simulate site --sensors 200 --points 30 --samples 100 --out "$SITE" >/dev/null
echo "site: $(du -h "$SITE" | cut -f1) ($SITE)"

Xvfb "$DISP" -screen 0 1600x1000x24 >"$WORK/xvfb.log" 2>&1 &
XVFB=$!
APP=
cleanup() {
    [ -n "$APP" ] && kill "$APP" 2>/dev/null || true
    kill "$XVFB" 2>/dev/null || true
}
trap cleanup EXIT
export DISPLAY=$DISP
sleep 1

BORESIGHT_RECOVERY_DIR=$WORK/recovery "$BIN" --frame-log "$LOG" "$SITE" >"$WORK/app.log" 2>&1 &
APP=$!
WIN=$(timeout 30 xdotool search --sync --name Boresight | head -1)
# Without focus the keystrokes go nowhere.
xdotool windowfocus "$WIN"
# Let it open the file and aggregate the samples.
sleep 12

# Edits: the S000 yaw cell of the sensors table (window 1366 x 768 at the top left), typed.
# The first edit starts the 10 s autosave clock.
edit() {
    xdotool mousemove 488 616 click --repeat 2 1
    sleep 0.3
    xdotool type -- "$1"
    xdotool key Return
    sleep 0.3
    # Away from the field, so the shortcuts reach the app.
    xdotool mousemove 900 557 click 1
    sleep 0.5
}
edit -170
edit -160
# Save (the site has its file): the progress row in the status bar.
xdotool key ctrl+s
if [ -n "${SHOT:-}" ]; then
    sleep 0.1
    import -window root "$SHOT"
fi
sleep 3
# An edit, then wait past the autosave tick (the recovery file is written on the worker).
edit -150
sleep 12
# Drag the yaw cell for a while (frames that re-solve), then save once more.
xdotool mousemove 488 616 mousedown 1
for dx in $(seq 1 40); do
    xdotool mousemove $((488 + dx * 3)) 616
    sleep 0.02
done
xdotool mouseup 1
sleep 0.5
xdotool mousemove 900 557 click 1
xdotool key ctrl+s
sleep 3
# The app writes its log every 5 s while frames come, and at exit.
sleep 6
xdotool key ctrl+q
# Saved: Ctrl+Q closes without a question.
for _ in $(seq 1 30); do
    kill -0 "$APP" 2>/dev/null || break
    sleep 0.5
done
APP=
if [ ! -s "$LOG" ]; then
    echo "frame-times: no frame log was written ($WORK/app.log)" >&2
    exit 1
fi

awk -F, 'NR > 1 {
        n++; d[n] = $3; all[n] = $3
        if ($4 == 1) { b++; busy[b] = $3 } else { i++; idle[i] = $3 }
    }
    function show(name, arr, k,    j, m, tmp, p) {
        if (k == 0) { printf "%-26s no frames\n", name; return }
        for (j = 1; j <= k; j++) tmp[j] = arr[j]
        # insertion sort (a few thousand frames)
        for (j = 2; j <= k; j++) { m = tmp[j]; p = j - 1; while (p > 0 && tmp[p] > m) { tmp[p + 1] = tmp[p]; p-- } tmp[p + 1] = m }
        p = int(0.99 * k + 0.999999); if (p < 1) p = 1; if (p > k) p = k
        printf "%-26s %6d frames   p50 %7.2f ms   p99 %7.2f ms   max %7.2f ms\n", name, k, tmp[int((k + 1) / 2)], tmp[p], tmp[k]
    }
    END {
        show("all frames", all, n)
        show("no file job in flight", idle, i)
        show("file job in flight", busy, b)
    }' "$LOG"
echo "log: $LOG"
