#!/usr/bin/env bash
# The cost of sharding, measured: one process against n shards run one after another as separate
# processes plus their merge, for each n given; CPU seconds (user + sys, robust to other load) and
# wall seconds, partial sizes, and a byte comparison of the merged result.json with the whole run's.
#   scripts/shard-overhead.sh SPEC [SCALE] N...      e.g. scripts/shard-overhead.sh experiments/chi2-power.toml quick 2 8
set -euo pipefail
cd "$(dirname "$0")/.."
spec=${1:?usage: shard-overhead.sh SPEC [SCALE] N...}; shift
scale=quick
if [[ ${1:-} == quick || ${1:-} == full ]]; then scale=$1; shift; fi
bin=${MCVERIFY:-target/x86_64-unknown-linux-gnu/release/mcverify}
work=${WORK:-target/shard-overhead}/$(basename "$spec" .toml)-$scale
rm -rf "$work"; mkdir -p "$work"
clock() { # prints "cpu wall" of the command
  local f; f=$(mktemp)
  /usr/bin/time -f '%U %S %e' -o "$f" "$@" >/dev/null 2>&1
  awk '{printf "%.2f %.2f", $1 + $2, $3}' "$f"; rm -f "$f"
}
read -r cpu1 wall1 <<<"$(clock "$bin" run "$spec" --scale "$scale" --out "$work/whole")"
printf '%-28s %6s %10s %10s %10s %10s %12s %s\n' spec n cpu_s wall_s merge_s cpu_ratio partial_kib identical
printf '%-28s %6s %10s %10s %10s %10s %12s %s\n' "$(basename "$spec")" 1 "$cpu1" "$wall1" - 1.00 - -
for n in "$@"; do
  cpu=0; wall=0
  for ((m = 0; m < n; m++)); do
    read -r c w <<<"$(clock "$bin" run "$spec" --scale "$scale" --out "$work/parts$n" --shard "$m/$n")"
    cpu=$(awk -v a="$cpu" -v b="$c" 'BEGIN{print a + b}'); wall=$(awk -v a="$wall" -v b="$w" 'BEGIN{print a + b}')
  done
  read -r cm wm <<<"$(clock "$bin" merge "$work/parts$n"/partial-*.json -o "$work/merged$n")"
  cpu=$(awk -v a="$cpu" -v b="$cm" 'BEGIN{print a + b}'); wall=$(awk -v a="$wall" -v b="$wm" 'BEGIN{print a + b}')
  kib=$(du -sk "$work/parts$n" | cut -f1)
  same=no; cmp -s "$work/whole/result.json" "$work/merged$n/result.json" && same=yes
  printf '%-28s %6s %10s %10s %10s %10s %12s %s\n' "$(basename "$spec")" "$n" "$cpu" "$wall" "$wm" \
    "$(awk -v a="$cpu" -v b="$cpu1" 'BEGIN{printf "%.3f", a / b}')" "$kib" "$same"
done
