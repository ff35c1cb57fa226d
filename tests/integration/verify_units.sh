#!/bin/sh
# systemd-analyze verify on the units (ExecStart pointed at the built binary, nothing else
# changed) and the offline security exposure of saccaded.service, which must be <= 1.5, and of
# saccade-foxglove.service, which must be <= 2.0.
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
# The viewer server (docs/live-view.md): loopback only, exposure <= 2.0 (issue 29).
sed "s#/usr/bin/saccade-foxglove#$bin/saccade-foxglove#" "$src/systemd/saccade-foxglove.service" > "$tmp/saccade-foxglove.service"
out=$(systemd-analyze verify "$tmp/saccade-foxglove.service" 2>&1) || { echo "$out"; exit 1; }
if echo "$out" | grep -q saccade-foxglove; then echo "verify complained:"; echo "$out"; exit 1; fi
grep -q '^IPAddressAllow=localhost$' "$src/systemd/saccade-foxglove.service" || { echo "no IPAddressAllow=localhost"; exit 1; }
grep -q '^IPAddressDeny=any$' "$src/systemd/saccade-foxglove.service" || { echo "no IPAddressDeny=any"; exit 1; }
fscore=$(systemd-analyze security --offline=yes "$src/systemd/saccade-foxglove.service" 2>&1 | sed -n 's/.*Overall exposure level for saccade-foxglove.service: \([0-9.]*\).*/\1/p')
[ -n "$fscore" ] || { echo "no exposure figure for saccade-foxglove.service"; exit 1; }
echo "saccade-foxglove exposure $fscore"
awk -v s="$fscore" 'BEGIN { exit !(s <= 2.0) }' || { echo "saccade-foxglove exposure $fscore > 2.0"; exit 1; }
