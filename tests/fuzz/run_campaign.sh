#!/bin/bash
# One fuzzer at a time, one job, niced: tests/fuzz/run_campaign.sh [seconds] [targets...]
# (after `cargo +nightly fuzz build --fuzz-dir tests/fuzz -a -s none` from the repo root).
# Work corpus: tests/fuzz/corpus-work/<t> (seeded from corpus-raw/ and corpus/); logs in logs/.
cd "$(dirname "$0")"
secs=${1:-600}; shift
targets=${@:-csv kernel_spec budget geometry gp_model cascade}
B=target/x86_64-unknown-linux-gnu/release
mkdir -p logs artifacts
for t in $targets; do
  mkdir -p corpus-work/$t artifacts/$t
  cp -n corpus-raw/$t/* corpus-work/$t/ 2>/dev/null
  [ -d corpus/$t ] && cp -n corpus/$t/* corpus-work/$t/ 2>/dev/null
  dict=""; [ $t != csv ] && dict="-dict=json.dict"
  echo "$t start $(date -u +%T) files_before=$(ls corpus-work/$t | wc -l) bytes_before=$(du -sb corpus-work/$t | cut -f1)" >> logs/summary.txt
  nice -n 15 $B/$t corpus-work/$t -max_total_time=$secs -max_len=8192 -timeout=30 -rss_limit_mb=2048 \
    -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 -artifact_prefix=artifacts/$t/ $dict > logs/$t.log 2>&1
  echo "$t end $(date -u +%T) rc=$? files_after=$(ls corpus-work/$t | wc -l) bytes_after=$(du -sb corpus-work/$t | cut -f1) artifacts=$(ls artifacts/$t | wc -l)" >> logs/summary.txt
done
