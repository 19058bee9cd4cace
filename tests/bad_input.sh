#!/bin/sh
# bad_input.sh — each kind of bad input of crankmon-files(5) gets "FILE:LINE: what is wrong";
# the bad cycle is skipped and counted and the good ones are still analysed.
. "$srcdir/tests/lib.sh"
"$MKREC" "$T/good" "$ENGINE" 5 ticks 1e7 >/dev/null || exit 99
# speed.csv: 4 metadata lines and the header, then cycle c tooth k on line 6 + 118 c + k
L() { echo $((6 + 118 * $1 + $2)); }

# variant NAME SED-SCRIPT: a copy of the good recording with speed.csv edited
variant() { rm -rf "$T/$1"; cp -r "$T/good" "$T/$1"; sed -i "$2" "$T/$1/speed.csv"; }
# bad_row NAME LINE REPLACEMENT MESSAGE: one bad row in cycle 1 -> 4 rows, message
bad_row() {
    variant "$1" "$2c\\
$3"
    run_cm -b -o "$T/$1.csv" "$T/$1"
    expect_status 0 "$1"
    expect_err "$T/$1/speed.csv:$2: $4" "$1"
    expect_err "4 cycles analysed, 1 skipped as bad" "$1 count"
    expect_rows "$T/$1.csv" 4 "$1"
}
r=$(L 1 5)
bad_row short "$r" "1,5" "short row: 2 fields, the header has 3"
bad_row long "$r" "1,5,4000,7" "too many fields (the header has 3)"
bad_row word "$r" "1,5,abc" "ticks: 'abc' is not a finite number"
bad_row nan "$r" "1,5,nan" "ticks: 'nan' is not a finite number"
bad_row inf "$r" "1,5,inf" "ticks: 'inf' is not a finite number"
bad_row zero "$r" "1,5,0" "ticks: 0 must be positive"
bad_row negative "$r" "1,5,-4200" "ticks: -4200 must be positive"
bad_row huge "$r" "1,5,999999999999999" "ticks: 999999999999999 gives a tooth speed of"
bad_row fraction "$r" "1,5,4200.5" "ticks: 4200.5 is not a whole count"
bad_row tooth "$r" "1,118,4200" "tooth: '118' is not a tooth number from 0 to 117"
bad_row cycleword "$r" "one,5,4200" "cycle: 'one' is not a whole number"
bad_row twice "$r" "1,4,4237" "cycle 1: tooth 4 given twice; cycle skipped"

# a missing tooth: reported at the cycle's first line
variant missing "$(L 1 7)d"
run_cm -b -o "$T/missing.csv" "$T/missing"
expect_status 0 missing
expect_err "$T/missing/speed.csv:$(L 1 0): cycle 1: 1 of 118 teeth missing; cycle skipped" missing
expect_rows "$T/missing.csv" 4 missing

# a file cut mid-row: the partial row is not read as a number
variant cut '$d'
printf '4,117,42' >>"$T/cut/speed.csv"
run_cm -b -o "$T/cut.csv" "$T/cut"
expect_status 0 cut
expect_err "$T/cut/speed.csv:$(L 4 117): last row cut short (no end of line); dropped" cut
expect_rows "$T/cut.csv" 4 cut

# duplicated and decreasing cycles
variant dup "s/^\$//"
tail -n 118 "$T/good/speed.csv" | sed 's/^4,/2,/' >>"$T/dup/speed.csv"
run_cm -b -o "$T/dup.csv" "$T/dup"
expect_status 0 duplicated
expect_err "$T/dup/speed.csv:$(L 5 0): cycle 2 after cycle 4: cycle numbers must increase" dup
expect_rows "$T/dup.csv" 5 duplicated
check "one message for the repeated cycle, not one a row" test "$(grep -c 'cycle 2 after' "$T/err")" -eq 1

# CRLF line ends read the same as LF
variant crlf 's/$/\r/'
run_cm -b -o "$T/crlf.csv" "$T/crlf"
expect_status 0 crlf
run_cm -b -o "$T/lf.csv" "$T/good"
check "CRLF gives the same results" cmp -s "$T/crlf.csv" "$T/lf.csv"
check "CRLF: no messages" quiet

# a gap in cycle numbers is a gap, not an error
variant gap "$(L 2 0),$(L 2 117)d"
run_cm -b -o "$T/gap.csv" "$T/gap"
expect_status 0 gap
check "gap: no messages" quiet
expect_rows "$T/gap.csv" 4 gap

# files that stop the run
mkdir -p "$T/empty" && : >"$T/empty/speed.csv"
run_cm -b "$T/empty"
expect_status 65 "empty file"
expect_err "$T/empty/speed.csv: empty file: no header" "empty file"
mkdir -p "$T/header" && head -n 5 "$T/good/speed.csv" >"$T/header/speed.csv"
run_cm -b "$T/header"
expect_status 65 "header only"
expect_err "no whole cycle to analyse" "header only"
variant header2 's/^cycle,tooth,ticks$/cycle,tooth,tics/'
run_cm -b "$T/header2"
expect_status 65 "wrong columns"
expect_err "$T/header2/speed.csv:5: header must have the columns cycle,tooth,ticks" "wrong columns"
variant noclock '/clock_hz/d'
run_cm -b "$T/noclock"
expect_status 65 "no clock"
expect_err "ticks need the clock rate" "no clock"
mkdir -p "$T/binary" && head -c 65536 /dev/urandom >"$T/binary/speed.csv"
run_cm -b "$T/binary"
expect_status 65 "binary file"
run_cm -b "$T/nothing-here"
expect_status 66 "no recording"
expect_err "$T/nothing-here: no such recording" "no recording"
mkdir -p "$T/nospeed"
run_cm -b "$T/nospeed"
expect_status 66 "no speed.csv"

# one line of 1 MB is skipped, not stored
variant longline "$(L 1 5)s/\$/$(head -c 2000 /dev/zero | tr '\0' '7')/"
run_cm -b -o "$T/longline.csv" "$T/longline"
expect_status 0 "long line"
expect_rows "$T/longline.csv" 4 "long line"

# a single line of 1 GB: skipped with its message, never held in memory (the run is given
# 256 MB of address space where no sanitizer needs more), the cycles around it read
variant giant "$(L 2 5)d"
{ head -n "$(L 2 4)" "$T/good/speed.csv"; head -c 1073741824 /dev/zero | tr '\0' '7'; echo;
  tail -n +"$(L 2 6)" "$T/good/speed.csv"; } >"$T/giant/speed.csv"
if [ -z "${CM_SANITIZE:-}" ]; then
    ( ulimit -v 262144; "$CRANKMON" -b -o "$T/giant.csv" "$T/giant" >"$T/out" 2>"$T/err" )
else
    "$CRANKMON" -b -o "$T/giant.csv" "$T/giant" >"$T/out" 2>"$T/err"
fi
st=$?
expect_status 0 "a 1 GB line"
expect_err "$T/giant/speed.csv:$(L 2 5): line longer than 4096 bytes; skipped" "a 1 GB line"
expect_rows "$T/giant.csv" 4 "a 1 GB line: the other cycles"
rm -f "$T/giant/speed.csv"

# pressure.csv: a bad row leaves that cycle to speed alone, and says so
P() { echo $((2 + 720 * $1 + $2)); }
rm -rf "$T/poff" && cp -r "$T/good" "$T/poff"
sed -i "$(P 2 3)s/^2,1.5,/2,1.25,/" "$T/poff/pressure.csv"
run_cm -b -o "$T/poff.csv" "$T/poff"
expect_status 0 "pressure off grid"
expect_err "$T/poff/pressure.csv:$(P 2 3): theta_deg: 1.25 is off the 0.5-degree pressure grid" poff
expect_err "5 cycles analysed, 0 skipped as bad, 1 without pressures" "pressure off grid count"
expect_rows "$T/poff.csv" 5 "pressure off grid"
check "the cycle without pressures has no velocity residual" test -z "$(col "$T/poff.csv" dw_rms 3)"
check "the others have one" test -n "$(col "$T/poff.csv" dw_rms 4)"
rm -rf "$T/pnan" && cp -r "$T/good" "$T/pnan"
sed -i "$(P 1 10)s/,[^,]*\$/,nan/" "$T/pnan/pressure.csv"
run_cm -b -o "$T/pnan.csv" "$T/pnan"
expect_err "$T/pnan/pressure.csv:$(P 1 10): p6_MPa: 'nan' is not a finite number" "pressure NaN"
rm -rf "$T/pcol" && cp -r "$T/good" "$T/pcol"
sed -i '1s/,p6_MPa//' "$T/pcol/pressure.csv"
run_cm -b -o "$T/pcol.csv" "$T/pcol"
expect_err "header has no column p6_MPa (the engine has 6 cylinders)" "pressure column"
expect_rows "$T/pcol.csv" 5 "speed goes on without pressures"
summary
