#!/usr/bin/env bash
# Coverage-guided fuzzing of every target in fuzz/ (cargo fuzz on the nightly toolchain, with
# AddressSanitizer and debug assertions), each for SECONDS (default 600) or 10^6 inputs
# (SFCNET_FUZZ_RUNS), whichever comes first, 1 s per input at most and 2 GB of memory at most. New inputs go to data/fuzz/corpus/TARGET (the committed corpus in
# fuzz/corpus/TARGET seeds it); crashes go to fuzz/artifacts/TARGET. Prints a table of
# executions, time, peak memory and findings (also written to data/fuzz/summary.md).
#
# Usage: bash scripts/fuzz.sh [SECONDS] [TARGET...]
#        SFCNET_FUZZ_MERGE=1 bash scripts/fuzz.sh ...   # then minimise into fuzz/corpus
# Not part of CI (too long); CI replays the committed corpora (tests/fuzz_corpus.rs).
set -euo pipefail
cd "$(dirname "$0")/.."

secs=${1:-600}
shift || true
if [ $# -gt 0 ]; then
  targets=("$@")
else
  mapfile -t targets < <(sed -n 's/^name = "\(.*\)"$/\1/p' fuzz/Cargo.toml | grep -v '^sfcnet-fuzz$')
fi

if ! rustup run nightly cargo fuzz --version >/dev/null 2>&1; then
  echo "installing cargo-fuzz 0.13.1 from crates.io"
  cargo install cargo-fuzz --version 0.13.1 --locked
fi

fuzz() { (cd fuzz && cargo +nightly fuzz "$@"); }
echo "building the targets (release, debug assertions, AddressSanitizer)"
fuzz build -O -a

mkdir -p data/fuzz/logs
summary=data/fuzz/summary.md
{
  echo "| target | seconds | executions | exec/s | corpus (files) | peak RSS (MB) | findings |"
  echo "|---|---:|---:|---:|---:|---:|---|"
} > "$summary"
for t in "${targets[@]}"; do
  work="data/fuzz/corpus/$t"
  mkdir -p "$work" "fuzz/artifacts/$t"
  before=$(find "fuzz/artifacts/$t" -type f | wc -l)
  log="data/fuzz/logs/$t.log"
  echo "== $t: ${secs}s"
  start=$SECONDS
  # -rss_limit_mb/-malloc_limit_mb: an input that makes us allocate over 2 GB is a finding.
  fuzz run -O -a "$t" "../$work" "corpus/$t" -- \
    -max_total_time="$secs" -runs="${SFCNET_FUZZ_RUNS:-1000000}" -timeout=1 -rss_limit_mb=2048 -malloc_limit_mb=2048 \
    -print_final_stats=1 > "$log" 2>&1 || true
  # libFuzzer's own time (cargo fuzz may rebuild first); the wall time when it did not finish.
  took=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
  took=${took:-$((SECONDS - start))}
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
  files=$(find "$work" "fuzz/corpus/$t" -type f | wc -l)
  after=$(find "fuzz/artifacts/$t" -type f | wc -l)
  found=$((after - before))
  findings="none"
  if [ "$found" -gt 0 ]; then
    findings="$found new in fuzz/artifacts/$t ($(grep -m1 -oE 'panicked at [^:]+:[0-9]+|ERROR: [A-Za-z]+: [a-z-]+|Timeout|out-of-memory' "$log" || echo see "$log"))"
  fi
  rate=$(( ${execs:-0} / (took > 0 ? took : 1) ))
  echo "| $t | $took | ${execs:-?} | $rate | $files | ${rss:-?} | $findings |" | tee -a "$summary"
  if [ "${SFCNET_FUZZ_MERGE:-0}" = 1 ]; then
    # Minimise the committed corpus together with what was found (libFuzzer's merge keeps one
    # input per new coverage feature).
    rm -rf "fuzz/corpus/$t.min" && mkdir -p "fuzz/corpus/$t.min"
    fuzz run -O -a "$t" "corpus/$t.min" "corpus/$t" "../$work" -- -merge=1 -timeout=1 -rss_limit_mb=2048 \
      > "data/fuzz/logs/$t.merge.log" 2>&1
    rm -rf "fuzz/corpus/$t" && mv "fuzz/corpus/$t.min" "fuzz/corpus/$t"
  fi
done
echo
cat "$summary"
