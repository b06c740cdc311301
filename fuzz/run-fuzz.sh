#!/bin/sh
# Runs one AFL++ target for a fixed time: ./run-fuzz.sh <target> <seconds> [out-dir]
# Targets: legacy ron obj image. Build first: cargo afl build --release
set -eu
t=$1; secs=$2; out=${3:-out}
dict=""
[ -f "dict/$t.dict" ] && dict="-x dict/$t.dict"
export AFL_SKIP_CPUFREQ=1 AFL_NO_AFFINITY=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1
# 2 s per input is a hang; 512 MB is an OOM.
exec cargo afl fuzz -i "corpus/$t" -o "$out/$t" $dict -t 2000 -m 512 -V "$secs" "${CARGO_TARGET_DIR:-target}/release/$t"
