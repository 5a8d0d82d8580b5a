#!/usr/bin/env bash
# Runs every fuzz target for a bounded time with cargo fuzz (libFuzzer), each
# growing its corpus under fuzz/corpus/TARGET, then prints executions per
# target. Needs a nightly toolchain and cargo-fuzz:
#   rustup toolchain install nightly && cargo install cargo-fuzz
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET (60)] [TARGET ...]
# Crashes land in fuzz/artifacts/TARGET/; replay one with
#   cargo +nightly fuzz run TARGET fuzz/artifacts/TARGET/crash-...
# The corpus is replayed on stable by `cargo test --test fuzz_corpus`.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(ls fuzz/fuzz_targets | sed 's/\.rs$//')
fi
cargo +nightly fuzz build -O "${targets[@]/#/}" >/dev/null 2>&1 || cargo +nightly fuzz build -O
printf '%-16s %8s %12s %10s %8s\n' target seconds executions exec/s corpus
failed=0
for t in "${targets[@]}"; do
  log="fuzz/${t}.log"
  if ! cargo +nightly fuzz run -O "$t" -- -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 >"$log" 2>&1; then
    echo "$t: FAILED, see $log and fuzz/artifacts/$t/"
    failed=1
    continue
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  n=$(ls "fuzz/corpus/$t" | wc -l)
  printf '%-16s %8s %12s %10s %8s\n' "$t" "$secs" "$execs" "$rate" "$n"
  rm -f "$log"
done
exit $failed
