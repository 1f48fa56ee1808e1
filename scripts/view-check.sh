#!/bin/bash
# Checks `getup view` without a screen: runs it under a virtual X display (Xvfb), presses P (push)
# and Backspace (new fall), and takes a screenshot after each. Needs Debian's xvfb, xdotool and
# imagemagick (apt-get install xvfb xdotool imagemagick) and a build with the viewer:
#   cargo build -p getup-cli --features viewer && scripts/view-check.sh
# The viewer logs each push and new fall on stderr (OUT/view.err).
set -u
cd "$(dirname "$0")/.."
BIN=${BIN:-target/debug/getup}
OUT=${OUT:-/tmp/view-check}
POLICY=${POLICY:-results/a1-ksi/policy}
mkdir -p $OUT
Xvfb :99 -screen 0 1280x800x24 > $OUT/xvfb.log 2>&1 &
XPID=$!
sleep 2
export DISPLAY=:99
$BIN view --policy $POLICY --seconds ${SECS:-40} > $OUT/view.out 2> $OUT/view.err &
VPID=$!
sleep ${FIRST:-12}
import -window root $OUT/shot-1.png
WID=$(xdotool search --onlyvisible --name . | head -1)
echo "window $WID: $(xdotool getwindowname $WID 2>/dev/null)" >> $OUT/view.out
xdotool windowfocus $WID 2>/dev/null
xdotool mousemove 640 400
xdotool key p
sleep 1
import -window root $OUT/shot-2-push.png
sleep 4
xdotool key BackSpace
sleep 1
import -window root $OUT/shot-3-newfall.png
wait $VPID; echo "view exit $?" >> $OUT/view.out
kill $XPID
echo "screenshots in $OUT:"; ls $OUT
