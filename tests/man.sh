#!/bin/sh
# man.sh — the manual pages render without a single warning (groff -man -ww).
. "$srcdir/tests/lib.sh"
command -v groff >/dev/null 2>&1 || { echo "groff missing: skipped"; exit 77; }
for page in man/crankmon.1 man/crankmon-engine.5 man/crankmon-sim.1; do
    LC_ALL=C groff -man -ww -z "$srcdir/$page" >"$T/w" 2>&1
    check "$page renders without warnings: $(head -c 300 "$T/w")" test ! -s "$T/w"
done
# every long option of --help is in the manual
"$CRANKMON" --help | grep -o -- '--[a-z][a-z-]*' | sort -u >"$T/opts"
while read -r opt; do
    check "crankmon(1) documents $opt" grep -q -- "$(echo "$opt" | sed 's/-/\\\\-/g')" \
        "$srcdir/man/crankmon.1"
done <"$T/opts"
check "help lists options" test -s "$T/opts"
"$CRANKMON_SIM" --help | grep -o -- '--[a-z][a-z-]*' | sort -u >"$T/simopts"
while read -r opt; do
    check "crankmon-sim(1) documents $opt" grep -q -- "$(echo "$opt" | sed 's/-/\\\\-/g')" \
        "$srcdir/man/crankmon-sim.1"
done <"$T/simopts"
summary
