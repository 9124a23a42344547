#!/bin/bash
# The viewer's figures in docs/viewer.md, "Figures", from one run: `render`'s offscreen frame
# and `view` with each present mode, side by side on the same character, size and frame count,
# under one Xvfb server (Xvfb does not pace presentation, so fifo is not held to a refresh rate).
#
#   tests/view/figures.sh [path/to/marionette]     (default target/release/marionette)
#
# Needs ../shared/data (sveta and the 02_01 walk) and xvfb-run.
set -euo pipefail
bin=${1:-target/release/marionette}
data=${DATA:-../shared/data}
pin=$data/pinocchio/cmu02_nothumbs
frames=${FRAMES:-300}
size=${SIZE:-512x512}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
character=(--mesh "$data/mesh/sveta.obj" --rig "$pin/skeleton.out" --weights "$pin/attachment.out"
  --joint-map "$pin/joint_names.txt" --asf "$data/mocap/02.asf" --amc "$data/mocap/02_01.amc"
  --retarget absolute --size "$size")
echo "# $(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg), $size, sveta 02_01"
# render: 86 output frames per pass of the clip; --frames selects AMC frames, so run the clip.
"$bin" render --quiet "${character[@]}" --out "$out/render" 2>&1 | grep -E "frames in" || true
"$bin" render "${character[@]}" --out "$out/render" 2>&1 | grep -E "frames in"
for mode in fifo mailbox immediate; do
  xvfb-run -a -s "-screen 0 1280x1024x24" "$bin" view "${character[@]}" --no-hud \
    --present "$mode" --present-frames "$frames" 2>&1 | grep -E "^view:|falls back|not offered"
done
