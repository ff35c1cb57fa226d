#!/bin/sh
# The recording tests of docs/recording.md, through the real saccade-bench:
#   recording.sh make   BIN_DIR SOURCE_DIR OUT  records a simulated search into OUT/search.bag
#                                               (and its fixation log into OUT/recorded.txt): the
#                                               paper's search of the default room, 11 fixations,
#                                               83 SIFT runs, negatives and lower bands
#   recording.sh clean  BIN_DIR SOURCE_DIR OUT  removes OUT (the bag is some 300 MB)
#   recording.sh replay BIN_DIR SOURCE_DIR OUT  replays it: the same fixation log, line for line
#   recording.sh python BIN_DIR SOURCE_DIR OUT  opens it with Debian's python3-rosbag (read_bag.py)
#   recording.sh gap    BIN_DIR SOURCE_DIR OUT  a copy without the second PTU move (written by
#                                               python3-rosbag) replays to a report naming the
#                                               missing fixation and the nearest recorded one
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
gap)
  /usr/bin/python3 - "$out/search.bag" "$out/gap.bag" <<'PY' || exit 1
import sys, rosbag
moves = 0
with rosbag.Bag(sys.argv[2], "w", compression="lz4") as out:
    for topic, msg, t in rosbag.Bag(sys.argv[1]).read_messages():
        if topic == "/ptu/command":
            moves += 1
            if moves == 2:
                continue  # the second fixation's move: its frames stay, unreachable
        out.write(topic, msg, t)
PY
  "$bin/saccade-bench" search --replay "$out/gap.bag" >"$out/gap.txt" 2>"$out/gap.err"
  # The bench's log (its faults) goes to stderr, the fixation lines to stdout (issue 29).
  grep -q "no telephoto frame recorded at pan .* the nearest recorded fixation is pan" "$out/gap.err" ||
    { echo "the replay did not name the missing fixation"; tail -n 20 "$out/gap.txt" "$out/gap.err"; exit 1; }
  grep -m1 "no telephoto frame recorded at pan" "$out/gap.txt"
  # Up to the gap the replay decided as recorded.
  decisions "$out/recorded.txt" | head -1 >"$out/first.recorded"
  decisions "$out/gap.txt" | head -1 >"$out/first.gap"
  diff "$out/first.recorded" "$out/first.gap" || { echo "the first fixation differs"; exit 1; }
  ;;
python)
  exec /usr/bin/python3 "$src/tests/integration/read_bag.py" "$out/search.bag"
  ;;
*)
  echo "usage: recording.sh make|replay|python|gap|clean BIN_DIR SOURCE_DIR OUT" >&2
  exit 64
  ;;
esac
