#!/bin/sh
# run-fuzz.sh SRCDIR BUILDDIR SECONDS CFLAGS LIBS — build each fuzz target with clang's
# libFuzzer, AddressSanitizer and UBSan, and run it for SECONDS on a copy of its seed corpus
# (new inputs it finds go to BUILDDIR/corpus-TARGET; crashes are saved as crash-* there:
# copy any into tests/fuzz/corpus/TARGET to keep it as a regression test).
set -eu
src=$(cd "$1" && pwd) build=$2 secs=$3 cflags=$4 libs=$5
mkdir -p "$build"
CC=${FUZZ_CC:-clang}
flags="-g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -DCM_LIBFUZZER"
lib="$src/src/lib/*.c $src/src/io/*.c"
console="$src/src/console/session.c $src/src/console/commands.c $src/src/console/report.c $src/src/console/plot.c $src/src/console/calibrate.c $src/src/console/commission.c $src/src/console/storectl.c $src/src/console/events.c"
status=0
for t in recording engine commands state follow pickup; do
    extra=""
    [ "$t" = commands ] && extra=$console
    # shellcheck disable=SC2086
    $CC $flags -I"$src/src" -I"$build/.." $cflags -o "$build/fuzz_$t" \
        "$src/tests/fuzz/fuzz_$t.c" $lib $extra $libs
    rm -rf "$build/corpus-$t" && cp -r "$src/tests/fuzz/corpus/$t" "$build/corpus-$t"
    echo "fuzz_$t: $secs s"
    ( cd "$build" && srcdir="$src" ASAN_OPTIONS=detect_leaks=1 \
        "./fuzz_$t" -max_total_time="$secs" -max_len=65536 -timeout=10 -rss_limit_mb=1024 \
        "corpus-$t" >"fuzz_$t.log" 2>&1 ) || status=1
    tail -n 3 "$build/fuzz_$t.log"
done
exit $status
