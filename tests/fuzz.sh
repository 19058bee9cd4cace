#!/bin/sh
# fuzz.sh — every fuzz target replays its seed corpus and every finding kept there (the
# plain drivers, without libFuzzer): a regression test for the parsers.
. "$srcdir/tests/lib.sh"
for t in recording engine commands state follow pickup; do
    set -- "$srcdir/tests/fuzz/corpus/$t"/*
    "$FUZZDIR/fuzz_$t" "$@" >"$T/out" 2>&1
    check "fuzz_$t replays its $# inputs without a crash or a broken promise ($(tail -c 200 "$T/out"))" \
        grep -q "$# passed, 0 failed" "$T/out"
done
summary
