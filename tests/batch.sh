#!/bin/sh
# batch.sh — crankmon --batch on recordings whose speed is exactly the rigid forward model:
# the residual is zero but for the timer's quantisation, in every speed form and format.
. "$srcdir/tests/lib.sh"

# a 1 GHz timer: a tooth lasts ~423,800 ticks, so quantisation leaves 125.66 * 0.408 / 423800
# = 1.2e-4 rad/s of residual: below 3e-4 rad/s
"$MKREC" "$T/fine" "$ENGINE" 5 ticks 1e9 || exit 99
run_cm -b -o "$T/fine.csv" "$T/fine"
expect_status 0 "fine timer"
expect_rows "$T/fine.csv" 5 "fine timer"
check "header names the fixed columns" \
    grep -q '^cycle,rpm,estimator,JE_kgm2,Th_Nm,gamma_deg,.*dw_rms,dw_rsr,dw0_rms,dw0_rsr' "$T/fine.csv"
check "rpm 1200 +- 0.01" within "$(col "$T/fine.csv" rpm 3)" 1199.99 1200.01
check "dw0_rms < 3e-4 rad/s on exact data" within "$(col "$T/fine.csv" dw0_rms 3)" 0 0.0003
check "dw0_rsr < 0.1 %" within "$(col "$T/fine.csv" dw0_rsr 3)" 0 0.1
# identification on data that is exactly the rigid model finds the engine file's J_E
check "J_E identified within 0.5 % of 4.004" within "$(col "$T/fine.csv" JE_kgm2 5)" 3.984 4.024
check "no harmonic torque found where there is none (< 5 N m)" within "$(col "$T/fine.csv" Th_Nm 5)" 0 5
check "identified model as good as the exact one" within "$(col "$T/fine.csv" dw_rms 5)" 0 0.0003
load=$(sed -n 's/^# load_Nm: //p' "$T/fine/speed.csv")
check "load torque recovered within 0.5 N m" within "$(col "$T/fine.csv" load_Nm 2)" \
    "$(awk -v l="$load" 'BEGIN { print l - 0.5 }')" "$(awk -v l="$load" 'BEGIN { print l + 0.5 }')"

# a 10 MHz free-running timer: each period's error is the difference e_k - e_(k+1) of
# uniform quantisation errors (variance 1/12 tick^2), so harmonic h of a 118-tooth cycle
# carries 4 sin^2(pi h / 118) / 12 of it; the residual is taken over orders 0..12, giving
# sqrt(2/118 * sum_h 4 sin^2(pi h/118) / 12) = 0.051 ticks, or 125.66 * 0.051 / 4238 =
# 0.0015 rad/s at 1200 rpm. Accept 0.0008 to 0.0025.
"$MKREC" "$T/q" "$ENGINE" 5 ticks 1e7 || exit 99
run_cm -b -o "$T/q.csv" "$T/q"
check "10 MHz: dw0_rms is the in-band quantisation noise" within "$(col "$T/q.csv" dw0_rms 4)" 0.0008 0.0025

# the three speed forms give the same answer
for form in period omega; do
    "$MKREC" "$T/$form" "$ENGINE" 5 "$form" 0 || exit 99
    run_cm -b -o "$T/$form.csv" "$T/$form"
    expect_status 0 "$form form"
    check "$form form: dw0_rms < 1e-5 rad/s" within "$(col "$T/$form.csv" dw0_rms 5)" 0 0.00001
    check "$form form: rpm" within "$(col "$T/$form.csv" rpm 5)" 1199.999 1200.001
done

# JSON lines
run_cm -b --format json -o - "$T/fine"
expect_status 0 json
check "json: 5 lines" test "$(grep -c '^{"cycle":[0-9]*,"rpm":1200' "$T/out")" -eq 5

# speed only: no forward model, empty cells, still one row a cycle
rm "$T/fine/pressure.csv"
run_cm -b -o "$T/sp.csv" "$T/fine"
expect_status 0 "speed only"
expect_rows "$T/sp.csv" 5 "speed only"
check "speed only: dw_rms empty" test -z "$(col "$T/sp.csv" dw_rms 1)"
check "speed only: J_E empty" test -z "$(col "$T/sp.csv" JE_kgm2 1)"
run_cm -b --format json "$T/fine"
check "speed only json: null" grep -q '"dw_rms":null' "$T/out"

# speed rows on standard input
"$CRANKMON" -b - <"$T/fine/speed.csv" >"$T/stdin.csv" 2>"$T/err"
check "stdin: status 0" test $? -eq 0
expect_rows "$T/stdin.csv" 5 "stdin"

# a four-stroke engine: 720-degree cycle, 60 teeth a revolution
"$MKREC" "$T/four" "$srcdir/share/engines/inline6-4s.ini" 3 ticks 1e9 1500 || exit 99
run_cm -b -e inline6-4s -o "$T/four.csv" "$T/four"
expect_status 0 "four-stroke"
expect_rows "$T/four.csv" 3 "four-stroke"
# rpm is revolutions over time; mkrec set the mean of the tooth speeds to 1500 rpm, and the
# two differ by about var(omega) / omega (1e-4 here, with 60 teeth and one firing per 120 deg)
check "four-stroke: rpm 1500" within "$(col "$T/four.csv" rpm 2)" 1499.7 1500.01
check "four-stroke: dw0_rms < 3e-4" within "$(col "$T/four.csv" dw0_rms 2)" 0 0.0003
check "four-stroke: J_E identified within 1 % of 3.1" within "$(col "$T/four.csv" JE_kgm2 3)" 3.069 3.131

# the bundled default recording is found under the data directory
mkdir -p "$T/dd/data" && ln -s "$srcdir/share/engines" "$T/dd/engines" && cp -r "$T/q" "$T/dd/data/healthy"
CRANKMON_DATADIR=$T/dd run_cm -b
expect_status 0 "default recording"
expect_rows "$T/out" 5 "default recording"

# the command line
run_cm --help
expect_status 0 help
for opt in --engine --batch --output --format --help --version; do
    check "help names $opt" grep -q -- "$opt" "$T/out"
done
run_cm --version
check "version" grep -q '^crankmon [0-9]' "$T/out"
run_cm --frobnicate
expect_status 64 "unknown option"
run_cm --format xml "$T/fine"
expect_status 64 "bad format"
run_cm -b -o /nonexistent/dir/out.csv "$T/fine"
expect_status 74 "unwritable output"
expect_err "/nonexistent/dir/out.csv: cannot write results" "unwritable output"

# standard output holds data, standard error the messages, each with the program's name
run_cm -b "$T/nonexistent"
expect_status 66 "a recording that is not there"
check "no header before the input has opened" test ! -s "$T/out"
check "the message says whose it is ($(head -c 200 "$T/err"))" grep -q "^crankmon: $T/nonexistent: " "$T/err"
run_cm -b -c "calibrate save $T/c.ini" "$srcdir/data/healthy"
expect_status 0 "calibrate save, then the results"
check "calibrate save: standard output starts with the CSV header" \
    sh -c "head -n 1 '$T/out' | grep -q '^cycle,rpm,estimator,'"
check "the calibration's news on standard error" \
    grep -q '^crankmon: calibration learned from 30 windows' "$T/err"

# export writes beside -o, in batch as at the console
run_cm -b -c "export results $T/x.csv" -o /dev/null "$T/fine"
expect_status 0 "export results beside -o"
expect_rows "$T/x.csv" 5 "export results with -o /dev/null"
run_cm -b -c "export results $T/x2.csv" -o "$T/o2.csv" "$T/fine"
check "export and -o: the same rows" cmp -s "$T/x2.csv" "$T/o2.csv"
run_cm -b -c "export results -" "$T/fine"
expect_status 65 "export to standard output"
expect_err "export: FILE must be a file" "export to standard output"

# commands without a meaning in batch mode say so, and change nothing
run_cm -b -c pause -c "step 3" -o "$T/p.csv" "$T/fine"
expect_status 0 "pause and step in batch"
expect_err "pause: the batch mode has no replay to pause" "pause in batch"
expect_err "step: the batch mode has no replay to step" "step in batch"
expect_rows "$T/p.csv" 5 "pause and step in batch: every cycle still"

# a baseline is saved only once learned: never windows = 0
run_cm -b -c "baseline save $T/b0.ini" "$T/fine"
expect_status 65 "baseline save with nothing learned"
expect_err "baseline save: no baseline learned to save" "baseline save with nothing learned"
check "no file" test ! -e "$T/b0.ini"
run_cm -b -c "baseline learn 3" -c "show params" -c "lambda 0.99" -c help \
    -c "baseline save $T/b3.ini" -o /dev/null "$T/fine"
expect_status 0 "baseline learn 3, other commands, baseline save"
check "the baseline from 3 windows" grep -qx "windows = 3" "$T/b3.ini"
summary
