#!/bin/sh
# make-corpus.sh MKREC ENGINE.ini — made the bad-input corpus in this folder (run once, from
# here; the files are kept, and tests/bad_corpus.sh reads them). Each case is a recording of
# the 6V-92TA (3 cycles of crankmon's own model, 118 teeth, 10 MHz ticks) with one kind of
# bad input, and an `expect` file: the exit status, the result rows that must still come
# out, and the messages (FILE:LINE: what), a path relative to the case's folder.
# The 1 GB line is not kept here; tests/bad_input.sh makes it.
set -eu
MKREC=$1 ENGINE=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$MKREC" "$T/good" "$ENGINE" 3 ticks 1e7 >/dev/null
L() { echo $((6 + 118 * $1 + $2)); } # speed.csv line of cycle c, tooth k
P() { echo $((2 + 720 * $1 + $2)); } # pressure.csv line of cycle c, point j
# case NAME STATUS ROWS [pressure]: start NAME from the good recording (speed only unless
# 'pressure'); the expect file gets the status and rows, msg adds messages
case_() {
    rm -rf "$1" && mkdir "$1"
    cp "$T/good/speed.csv" "$1/"
    [ "${4:-}" = pressure ] && cp "$T/good/pressure.csv" "$1/"
    printf 'status %s\nrows %s\n' "$2" "$3" >"$1/expect"
    cur=$1
}
msg() { printf 'message %s\n' "$1" >>"$cur/expect"; }
row() { sed -i "$(L 1 5)c\\
$2" "$1/speed.csv"; } # the bad row replaces cycle 1, tooth 5

r=$(L 1 5)
case_ short 0 2; row short "1,5"; msg "speed.csv:$r: short row: 2 fields, the header has 3"
msg "2 cycles analysed, 1 skipped as bad"
case_ long 0 2; row long "1,5,4000,7"; msg "speed.csv:$r: too many fields (the header has 3)"
case_ word 0 2; row word "1,5,abc"; msg "speed.csv:$r: ticks: 'abc' is not a finite number"
case_ nan 0 2; row nan "1,5,nan"; msg "speed.csv:$r: ticks: 'nan' is not a finite number"
case_ inf 0 2; row inf "1,5,-inf"; msg "speed.csv:$r: ticks: '-inf' is not a finite number"
case_ zero 0 2; row zero "1,5,0"; msg "speed.csv:$r: ticks: 0 must be positive"
case_ negative 0 2; row negative "1,5,-4200"; msg "speed.csv:$r: ticks: -4200 must be positive"
case_ huge 0 2; row huge "1,5,999999999999999"
msg "speed.csv:$r: ticks: 999999999999999 gives a tooth speed of"
case_ tooth 0 2; row tooth "1,118,4200"
msg "speed.csv:$r: tooth: '118' is not a tooth number from 0 to 117"
case_ twice 0 2; row twice "1,4,4237"; msg "speed.csv:$r: cycle 1: tooth 4 given twice; cycle skipped"
case_ missing-tooth 0 2; sed -i "$(L 1 7)d" missing-tooth/speed.csv
msg "speed.csv:$(L 1 0): cycle 1: 1 of 118 teeth missing; cycle skipped"
case_ decreasing 0 3; tail -n 118 "$T/good/speed.csv" | sed 's/^2,/1,/' >>decreasing/speed.csv
msg "speed.csv:$(L 3 0): cycle 1 after cycle 2: cycle numbers must increase"
case_ cut 0 2; sed -i '$d' cut/speed.csv; printf '2,117,42' >>cut/speed.csv
msg "speed.csv:$(L 2 117): last row cut short (no end of line); dropped"
case_ crlf 0 3; sed -i 's/$/\r/' crlf/speed.csv
case_ empty 65 0; : >empty/speed.csv; msg "speed.csv: empty file: no header"
case_ header-only 65 0; sed -i '6,$d' header-only/speed.csv; msg "no whole cycle to analyse"
case_ wrong-column 65 0; sed -i 's/^cycle,tooth,ticks$/cycle,tooth,tics/' wrong-column/speed.csv
msg "speed.csv:5: header must have the columns cycle,tooth,ticks"
case_ missing-column 65 0; sed -i 's/^cycle,tooth,ticks$/cycle,ticks/; s/^\([0-9]*\),[0-9]*,/\1,/' missing-column/speed.csv
msg "speed.csv:5: header must have the columns cycle,tooth,ticks"
case_ no-clock 65 0; sed -i '/clock_hz/d' no-clock/speed.csv; msg "ticks need the clock rate"
case_ binary 65 0; { printf '\177ELF\002\001\001\000'; head -c 4000 /dev/zero | tr '\0' '\001'; } >binary/speed.csv
msg "speed.csv:1: binary data (NUL byte) in a text file"
case_ pressure-off-grid 0 3 pressure
sed -i "$(P 1 3)s/^1,1.5,/1,1.25,/" pressure-off-grid/pressure.csv
msg "pressure.csv:$(P 1 3): theta_deg: 1.25 is off the 0.5-degree pressure grid"
msg "3 cycles analysed, 0 skipped as bad, 1 without pressures"
case_ pressure-nan 0 3 pressure
sed -i "$(P 2 10)s/,[^,]*\$/,nan/" pressure-nan/pressure.csv
msg "pressure.csv:$(P 2 10): p6_MPa: 'nan' is not a finite number"
case_ pressure-column 0 3 pressure; sed -i '1s/,p6_MPa//' pressure-column/pressure.csv
msg "header has no column p6_MPa (the engine has 6 cylinders)"
