#!/bin/sh
# systemd-analyze verify on the units (ExecStart pointed at the built binary, nothing else
# changed) and the offline security exposure of saccaded.service, which must be <= 1.5.
set -eu
src="$1"; bin="$2"
command -v systemd-analyze >/dev/null || { echo "skipped: systemd-analyze not installed"; exit 77; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sed "s#/usr/sbin/saccaded#$bin/saccaded#" "$src/systemd/saccaded.service" > "$tmp/saccaded.service"
cp "$src/systemd/saccaded.socket" "$tmp/"
out=$(systemd-analyze verify "$tmp/saccaded.service" "$tmp/saccaded.socket" 2>&1) || { echo "$out"; exit 1; }
if echo "$out" | grep -q saccade; then echo "verify complained:"; echo "$out"; exit 1; fi
score=$(systemd-analyze security --offline=yes "$src/systemd/saccaded.service" 2>&1 | sed -n 's/.*Overall exposure level for saccaded.service: \([0-9.]*\).*/\1/p')
[ -n "$score" ] || { echo "no exposure figure"; exit 1; }
echo "exposure $score"
awk -v s="$score" 'BEGIN { exit !(s <= 1.5) }' || { echo "exposure $score > 1.5"; exit 1; }
