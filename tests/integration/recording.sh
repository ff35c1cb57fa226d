#!/bin/sh
# The recording tests of docs/recording.md, through the real saccade-bench:
#   recording.sh make   BIN_DIR SOURCE_DIR OUT  records a simulated search into OUT/search.bag
#                                               (and its fixation log into OUT/recorded.txt): the
#                                               paper's search of the default room, 11 fixations,
#                                               83 SIFT runs, negatives and lower bands
#   recording.sh clean  BIN_DIR SOURCE_DIR OUT  removes OUT (the bag is some 300 MB)
#   recording.sh replay BIN_DIR SOURCE_DIR OUT  replays it: the same fixation log, line for line
#   recording.sh python BIN_DIR SOURCE_DIR OUT  opens it with Debian's python3-rosbag (read_bag.py)
set -u
mode=$1 bin=$2 src=$3 out=$4
mkdir -p "$out"
# The decisions of a fixation line, without its ground truth (a recording has none).
decisions() { grep '^fixation' "$1" | sed 's/  truth .*  w_CM/  w_CM/'; }
case "$mode" in
make)
  rm -f "$out/search.bag"
  "$bin/saccade-bench" search --scene "$src/config/scenes/default.yaml" --no-evidence --record "$out/search.bag" \
    >"$out/recorded.txt" 2>"$out/recorded.err" || { cat "$out/recorded.txt" "$out/recorded.err"; exit 1; }
  grep -q '^recorded ' "$out/recorded.err" || { echo "no 'recorded' line"; cat "$out/recorded.err"; exit 1; }
  grep ' 0 dropped' "$out/recorded.err" >/dev/null || { echo "the lockstep recording dropped messages"; exit 1; }
  ;;
replay)
  "$bin/saccade-bench" search --replay "$out/search.bag" >"$out/replayed.txt" 2>"$out/replayed.err" ||
    { cat "$out/replayed.txt" "$out/replayed.err"; exit 1; }
  decisions "$out/recorded.txt" >"$out/recorded.decisions"
  decisions "$out/replayed.txt" >"$out/replayed.decisions"
  n=$(wc -l <"$out/recorded.decisions")
  [ "$n" -gt 0 ] || { echo "the recorded search made no fixation"; exit 1; }
  diff "$out/recorded.decisions" "$out/replayed.decisions" || { echo "the replay decided otherwise"; exit 1; }
  echo "replay: the same $n fixations"
  ;;
clean)
  rm -rf "$out"
  ;;
python)
  exec /usr/bin/python3 "$src/tests/integration/read_bag.py" "$out/search.bag"
  ;;
*)
  echo "usage: recording.sh make|replay|python|clean BIN_DIR SOURCE_DIR OUT" >&2
  exit 64
  ;;
esac
