#!/bin/sh
# integrity.sh — nothing lost, nothing invented (issue 12): long INI lines and repeated keys
# refused, state files checked against the session, write errors seen, outputs that are
# inputs refused, engines the model cannot serve refused, empty answers said.
. "$srcdir/tests/lib.sh"
D=$srcdir/data
"$MKREC" "$T/rec" "$ENGINE" 30 ticks 1e9 >/dev/null || exit 99
# good state files to edit
run_cm -b -c "baseline learn 3" -c "baseline save $T/b.ini" -o /dev/null "$T/rec"
check "a baseline to edit" test -s "$T/b.ini"
run_cm -b -c "calibrate save $T/c.ini" "$D/healthy"
check "a calibration to edit" test -s "$T/c.ini"
run_cm -b -c "wheel learn $T/w.ini $D/healthy $D/commission-600Nm" -c quit
check "a wheel to edit" test -s "$T/w.ini"
x198=$(printf '%198s' '' | tr ' ' x)

# --- 6: a line longer than libinih's buffer is refused, its tail never read as a key -----
# after_line FILE PATTERN TEXT OUT: OUT is FILE with line TEXT after the first PATTERN
after_line() { awk -v p="$2" -v t="$3" '{ print } !done && $0 ~ p { print t; done = 1 }' "$1" >"$4"; }
after_line "$ENGINE" '^\[engine\]' "#${x198}crank_mode_Hz = 50" "$T/long.ini"
ln=$(grep -n "^#xxx" "$T/long.ini" | cut -d: -f1)
run_cm -b -e "$T/long.ini" -c "show engine" -c quit
expect_status 78 "engine: a long line"
expect_err "$T/long.ini:$ln: line too long (more than 199 characters)" "engine: long line message"
check "engine: no crank mode read from the tail" test -z "$(grep '50 Hz' "$T/out")"
# a line of 199 characters is read whole
after_line "$ENGINE" '^\[engine\]' "#${x198}" "$T/fits.ini"
run_cm -b -e "$T/fits.ini" -c quit
expect_status 0 "engine: a line of 199 characters"
for f in b c w; do
    after_line "$T/$f.ini" '^\[(baseline|calibration|wheel)\]' "#${x198}floor = 0.5" "$T/long-$f.ini"
    ln=$(grep -n "^#xxx" "$T/long-$f.ini" | cut -d: -f1)
    opt=$(case $f in b) echo --baseline ;; c) echo --calibration ;; w) echo --wheel ;; esac)
    run_cm -b "$opt" "$T/long-$f.ini" -c "show faults" -c quit
    expect_status 65 "$opt: a long line"
    expect_err "$T/long-$f.ini:$ln: line too long" "$opt: long line message"
done

# --- 7: a key given twice is refused, and the baseline must fit the session --------------
twice() { after_line "$T/$1.ini" "$2" "$3" "$T/twice-$1.ini"; }
twice b '^mu = ' 'mu = 2, 2, 2, 2, 2, 2'
twice c '^w = ' 'w = 9'
twice w '^t5 = ' 't5 = 900'
for f in b c w; do
    opt=$(case $f in b) echo --baseline ;; c) echo --calibration ;; w) echo --wheel ;; esac)
    run_cm -b "$opt" "$T/twice-$f.ini" -o "$T/o.csv" "$T/rec"
    expect_status 65 "$opt: a key given twice"
    expect_err "given twice (first on line" "$opt: given twice message"
done
sed 's/^cylinders = 6/cylinders = 8/' "$T/b.ini" >"$T/b8.ini"
run_cm -b --baseline "$T/b8.ini" -o "$T/o.csv" "$T/rec"
expect_status 65 "baseline for 8 cylinders"
expect_err "cylinders: 8, the engine has 6" "baseline cylinders message"
run_cm -b --baseline "$T/b.ini" -c "average 5" -o "$T/o.csv" "$T/rec"
expect_status 65 "baseline learned at average 1, run at 5"
expect_err "average: learned over windows of 1 cycles, the analysis averages 5" "baseline average message"
run_cm -b -c "average 5" -c "baseline load $T/b.ini" -o "$T/o.csv" "$T/rec"
expect_status 65 "baseline load at another average"
sed '/^engine = /d' "$T/b.ini" >"$T/bnoeng.ini"
run_cm -b --baseline "$T/bnoeng.ini" -o "$T/o.csv" "$T/rec"
expect_status 65 "baseline without engine"
expect_err "engine: missing" "baseline without engine message"
run_cm -b --baseline "$T/b.ini" -o "$T/o.csv" "$T/rec"
expect_status 0 "the good baseline still loads"
# a repeated metadata line of speed.csv
cp -r "$T/rec" "$T/meta2"
sed -i '2a\
# clock_hz: 2000000000' "$T/meta2/speed.csv"
run_cm -b -o "$T/o.csv" "$T/meta2"
expect_status 65 "speed.csv: clock_hz twice"
expect_err "$T/meta2/speed.csv:3: clock_hz: given twice (first on line 2)" "clock_hz twice message"

# --- 5: write errors are seen; state files replaced whole ---------------------------------
"$CRANKMON" -b -c report "$T/rec" >/dev/full 2>"$T/err"
st=$?
expect_status 74 "report to a full device"
expect_err "crankmon: standard output: write error: No space left on device" "report write error"
"$CRANKMON" --help >/dev/full 2>"$T/err"
st=$?
expect_status 74 "--help to a full device"
"$CRANKMON" -b -c help -c quit >/dev/full 2>"$T/err"
st=$?
expect_status 74 "help to a full device"
# a state file onto a full device: a link to /dev/full (never /dev/full itself: an old
# crankmon would rename its temporary file over it)
ln -s /dev/full "$T/full"
for cmd in "baseline save" "calibrate save"; do
    run_cm -b -c "baseline load $T/b.ini" -c "$cmd $T/full" -o /dev/null "$D/healthy"
    check "$cmd to a full device fails ($st)" test "$st" -ne 0
    expect_err "$T/full: write error: No space left on device" "$cmd write error"
    check "$cmd: the link is kept" test -L "$T/full"
done
# a saved file replaces the old one whole, by a rename: a new inode, no temporary left
cp "$T/b.ini" "$T/b2.ini"
ino=$(stat -c %i "$T/b2.ini")
run_cm -b -c "baseline load $T/b.ini" -c "baseline save $T/b2.ini" -c quit
expect_status 0 "baseline save over an old file"
check "replaced by a rename" test "$(stat -c %i "$T/b2.ini")" != "$ino"
check "no temporary file left" test "$(ls "$T" | grep -c 'b2.ini.')" -eq 0

# --- 8: engines the model cannot serve are refused when the engine file is loaded -------
# even N N: the engine file with N evenly spaced cylinders and a rigid crank
even() {
    awk -v n="$1" 'BEGIN { for (i = 0; i < n; i++) { ph = ph (i ? ", " : "") 360 * i / n; lb = lb (i ? ", " : "") "c" i } }
        /^cylinders =/ { print "cylinders = " n; next } /^phase_deg =/ { print "phase_deg = " ph; next }
        /^labels =/ { print "labels = " lb; next } /^crank_mode_Hz/ { next } { print }' "$ENGINE" >"$T/even$1.ini"
}
even 8
run_cm -b -e "$T/even8.ini" -c quit
expect_status 0 "8 evenly spaced cylinders: served"
for n in 12 16 24; do
    even $n
    ln=$(grep -n '^phase_deg' "$T/even$n.ini" | cut -d: -f1)
    run_cm -b -e "$T/even$n.ini" "$T/rec"
    expect_status 78 "$n evenly spaced cylinders: refused"
    expect_err "$T/even$n.ini:$ln: phase_deg: the cylinders' template torques cannot be told apart" "$n cylinders message"
    check "$n cylinders: no result row" test ! -s "$T/out"
done
sed 's/^teeth = 118/teeth = 24/' "$ENGINE" >"$T/t24.ini"
ln=$(grep -n '^teeth' "$T/t24.ini" | cut -d: -f1)
run_cm -b -e "$T/t24.ini" "$T/rec"
expect_status 78 "24 teeth: refused"
expect_err "$T/t24.ini:$ln: teeth: 24 teeth cannot resolve the 12 engine orders" "24 teeth message"
sed 's/^teeth = 118/teeth = 25/' "$ENGINE" >"$T/t25.ini"
run_cm -b -e "$T/t25.ini" -c quit
expect_status 0 "25 teeth: served"
sed 's/^p0_MPa = .*/p0_MPa = 11/' "$ENGINE" >"$T/p0.ini"
ln=$(grep -n '^p0_MPa' "$T/p0.ini" | cut -d: -f1)
run_cm -b -e "$T/p0.ini" "$T/rec"
expect_status 78 "p0 = pmax: refused"
expect_err "$T/p0.ini:$ln: p0_MPa: 11 MPa must be below pmax_MPa (11 MPa)" "p0 message"

# --- 9: an empty answer says what happened ------------------------------------------------
run_cm -b -c "average 1000" -o "$T/o9.csv" "$T/rec"
expect_status 65 "average 1000 on 30 cycles"
expect_err "no result: 30 cycles at the end, fewer than a window of 1000 (average): not analysed" "average 1000 message"
run_cm -b -c "average 7" -o "$T/o9.csv" "$T/rec"
expect_status 0 "average 7 on 30 cycles"
expect_rows "$T/o9.csv" 4 "average 7 on 30 cycles"
expect_err "2 cycles at the end, fewer than a window of 7 (average): not analysed" "the trailing partial window"
run_cm -b -c "seek 999999" -o "$T/o9.csv" "$T/rec"
expect_status 65 "seek past the end"
expect_err "no cycle at or after cycle 999999 (seek): the last is cycle 29" "seek past the end message"
run_cm -b -c "seek -1" -o "$T/o9.csv" "$T/rec"
expect_status 65 "seek -1"
expect_err "seek: -1 is not a cycle number (0 or more)" "seek -1 message"
run_cm -b -c "seek 25" -o "$T/o9.csv" "$T/rec"
expect_status 0 "seek 25"
expect_rows "$T/o9.csv" 5 "seek 25: cycles 25-29"
run_cm -b -c "wheel learn $T/w9.ini $D/healthy $D/healthy/../healthy" -c quit
check "wheel learn, one recording twice: refused ($st)" test "$st" -ne 0
expect_err "are the same recording: one operating point, not two" "wheel learn twice message"
check "wheel learn, one recording twice: no file" test ! -e "$T/w9.ini"

# --- 4: no output is one of the inputs ------------------------------------------------------
cp -r "$T/rec" "$T/r4"
sum4=$(cat "$T/r4/speed.csv" "$T/r4/pressure.csv" | cksum)
run_cm -b -o "$T/r4/speed.csv" "$T/r4"
check "-o onto speed.csv: refused ($st)" test "$st" -ne 0
expect_err "$T/r4/speed.csv: is an input of this run" "-o onto speed.csv message"
ln "$T/r4/speed.csv" "$T/hard.csv"
run_cm -b -o "$T/hard.csv" "$T/r4"
check "-o onto a hard link of speed.csv: refused ($st)" test "$st" -ne 0
run_cm -b -c "export pressure $T/r4/../r4/pressure.csv" -o /dev/null "$T/r4"
check "export pressure onto pressure.csv: refused ($st)" test "$st" -ne 0
expect_err "is an input of this run ($T/r4/pressure.csv)" "export pressure message"
run_cm -b -c "export results $T/r4/speed.csv" "$T/r4"
check "export results onto speed.csv: refused ($st)" test "$st" -ne 0
check "the recording is untouched" test "$(cat "$T/r4/speed.csv" "$T/r4/pressure.csv" | cksum)" = "$sum4"
cp "$ENGINE" "$T/e4.ini"
run_cm -b -e "$T/e4.ini" -c "baseline load $T/b.ini" -c "baseline save $T/e4.ini" -c quit
check "baseline save onto the engine file: refused ($st)" test "$st" -ne 0
check "the engine file is untouched" cmp -s "$ENGINE" "$T/e4.ini"
# a state file read whole at load may be saved over (a temporary file and a rename); the
# run's other inputs may not
cp "$T/c.ini" "$T/c5.ini"
ino=$(stat -c %i "$T/c5.ini")
run_cm -b --calibration "$T/c5.ini" -c "calibrate save $T/c5.ini" "$D/healthy"
expect_status 0 "calibrate save over the calibration just loaded"
check "calibrate save over the loaded one: replaced by a rename" test "$(stat -c %i "$T/c5.ini")" != "$ino"
run_cm -b --calibration "$T/c5.ini" -c quit
expect_status 0 "the calibration saved over the loaded one loads"
cp "$T/b.ini" "$T/b5.ini"
ino=$(stat -c %i "$T/b5.ini")
run_cm -b -c "baseline load $T/b5.ini" -c "baseline save $T/b5.ini" -c quit
expect_status 0 "baseline save over the baseline just loaded"
check "baseline save over the loaded one: replaced" test "$(stat -c %i "$T/b5.ini")" != "$ino"
check "baseline save over the loaded one: the same figures" \
    test "$(grep -E '^(mu|sd) = ' "$T/b5.ini")" = "$(grep -E '^(mu|sd) = ' "$T/b.ini")"
cp "$T/w.ini" "$T/w5.ini"
run_cm -b --wheel "$T/w5.ini" -c "wheel learn $T/w5.ini $D/healthy $D/commission-600Nm" -c quit
expect_status 0 "wheel learn over the wheel just loaded"
run_cm -b --wheel "$T/w5.ini" -c quit
expect_status 0 "the wheel learned over the loaded one loads"
# ... but results are written row by row, not renamed: never over a loaded state file
cp "$T/b.ini" "$T/bo.ini"
run_cm -b --baseline "$T/bo.ini" -o "$T/bo.ini" "$T/rec"
check "-o onto the loaded baseline: refused ($st)" test "$st" -ne 0
check "-o onto the loaded baseline: untouched" cmp -s "$T/b.ini" "$T/bo.ini"
# ... nor over a command file, which is read while its commands run
printf 'baseline load %s\nbaseline save %s\n' "$T/b.ini" "$T/cmds5" >"$T/cmds5"
cp "$T/cmds5" "$T/cmds5.orig"
run_cm -b -x "$T/cmds5" -c quit
check "baseline save onto the command file being read: refused ($st)" test "$st" -ne 0
expect_err "$T/cmds5: is an input of this run" "baseline save onto the command file message"
check "the command file is untouched" cmp -s "$T/cmds5" "$T/cmds5.orig"
# ... nor over a state file also read as something else (the engine file)
cp "$T/b.ini" "$T/be.ini"
run_cm -b -e "$T/e4.ini" --baseline "$T/be.ini" -c "baseline save $T/e4.ini" -c quit
check "baseline save onto the engine file with a baseline loaded: refused ($st)" test "$st" -ne 0
check "the engine file is still untouched" cmp -s "$ENGINE" "$T/e4.ini"
cp -r "$D/healthy" "$T/h4"
run_cm -b -c "wheel learn $T/h4/speed.csv $T/h4 $D/commission-600Nm" -c quit
check "wheel learn onto a recording: refused ($st)" test "$st" -ne 0
expect_err "is an input of this run" "wheel learn onto a recording message"
summary
