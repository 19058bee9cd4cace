#!/bin/sh
# valgrind.sh — a batch run of the bundled data under valgrind: no invalid access, no use
# of uninitialised memory, nothing definitely lost. Skipped without valgrind, and in the
# sanitizer build (which checks the same things its own way).
. "$srcdir/tests/lib.sh"
command -v valgrind >/dev/null 2>&1 || { echo "valgrind missing: skipped"; exit 77; }
[ -n "${CM_SANITIZE:-}" ] && { echo "sanitizer build: skipped"; exit 77; }
mkdir -p "$T/r"
# five cycles of the bundled recording keep it quick: every path still runs
head -n $((6 + 118 * 5)) "$srcdir/data/healthy/speed.csv" >"$T/r/speed.csv"
head -n $((3 + 720 * 5)) "$srcdir/data/healthy/pressure.csv" >"$T/r/pressure.csv"
vg="valgrind -q --error-exitcode=9 --leak-check=full --errors-for-leak-kinds=definite"
$vg "$CRANKMON" -b -o "$T/out.csv" "$T/r" 2>"$T/vg1"
check "batch run: valgrind clean ($(head -c 300 "$T/vg1"))" test $? -eq 0
$vg "$CRANKMON" -b -c "average 2" -c "calibrate save $T/cal.ini" -c "baseline learn 2" \
    -c "baseline save $T/b.ini" -c "export pressure $T/p.csv" -o "$T/out2.csv" "$T/r" 2>"$T/vg2"
check "calibrate, baseline, export: valgrind clean ($(head -c 300 "$T/vg2"))" test $? -eq 0
$vg "$CRANKMON" -b -c report "$T/r" >/dev/null 2>"$T/vg3"
check "report: valgrind clean ($(head -c 300 "$T/vg3"))" test $? -eq 0
$vg "$CRANKMON" -b --store "$T/h.sqlite" -c "average 2" -c "calibrate save $T/cal2.ini" \
    -c "baseline learn 2" -c "baseline save $T/b2.ini" -o /dev/null "$T/r" 2>"$T/vg4" &&
    $vg "$CRANKMON" -b --store "$T/h.sqlite" -c history -c "history 3L" >/dev/null 2>>"$T/vg4"
check "the store, history: valgrind clean ($(head -c 300 "$T/vg4"))" test $? -eq 0
check "results were written" test "$(rows "$T/out.csv")" -eq 5
summary
