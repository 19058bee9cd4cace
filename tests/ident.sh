#!/bin/sh
# ident.sh — identification through the real binary: the command language, the report,
# and the targets on simulated test-cell recordings (seeds used nowhere else).
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:?}

# commands change the estimator; a bad one says why, names its origin, and stops the run
"$MKREC" "$T/m" "$ENGINE" 3 ticks 1e9 >/dev/null || exit 99
run_cm -b -c "estimator ge" -o "$T/ge.csv" "$T/m"
expect_status 0 "estimator ge"
check "estimator column says ge" test "$(col "$T/ge.csv" estimator 3)" = ge
run_cm -b -c "estimator sls" -c "average 3" -o "$T/sls.csv" "$T/m"
check "average 3: one row for three cycles" test "$(rows "$T/sls.csv")" -eq 1
check "sls over the window: J_E 4.004 +- 0.5 %" within "$(col "$T/sls.csv" JE_kgm2 1)" 3.984 4.024
run_cm -b -c "lambda 1.5" "$T/m"
expect_status 65 "lambda 1.5 refused"
expect_err "crankmon: -c: lambda: lambda must be above 0 and at most 1" "lambda message"
check "a refused command writes no results" test ! -s "$T/out"
run_cm -b -c "frobnicate 3" "$T/m"
expect_status 65 "unknown command"
expect_err "crankmon: -c: unknown command 'frobnicate' (try 'help')" "unknown command message"
run_cm -b -c "estimator kalman" "$T/m"
expect_err "estimator: 'kalman' is not sls, ge or lsef" "bad estimator"
run_cm -b -c "orders 59" "$T/m"
expect_err "orders: the derivative's cut-off must be above 0 and below half the teeth" "orders"
# every command reads its numbers one way: a number, and a whole one in range where asked
for c in "average 2.5|average: 2.5 is not a whole number of cycles from 1 to 100000" \
    "average 0|average: 0 is not a whole number" "average x|average: 'x' is not a number" \
    "baseline learn 1|baseline learn: 1 is not a whole number of windows from 2" \
    "baseline learn 3e|baseline learn: '3e' is not a number" \
    "step 0.5|step: 0.5 is not a whole number of cycles from 1" "step inf|step: 'inf' is not a number" \
    "seek 1.5|seek: 1.5 is not a cycle number" "seek 1e10|seek: 1e10 is not a cycle number" \
    "rate -1|rate: -1 is not from 0 to 1000000" "lambda nan|lambda: 'nan' is not a number"; do
    run_cm -b -c "${c%%|*}" "$T/m"
    expect_status 65 "${c%%|*}"
    expect_err "-c: ${c#*|}" "${c%%|*}"
done
printf '# a command file\n\nestimator lsef bounded   # the thesis form\nlambda 0.99\ngain two\nquit\n' >"$T/cmds"
run_cm -b -x "$T/cmds" "$T/m"
expect_status 65 "command file with a bad line"
expect_err "$T/cmds:5: gain: 'two' is not a number" "command file message names FILE:LINE"
printf 'source %s\n' "$T/cmds" >"$T/outer"
run_cm -b -x "$T/outer" "$T/m"
expect_err "$T/cmds:5: gain: 'two' is not a number" "source: the inner file's line"
printf 'estimator sls\nquit\nestimator bogus\n' >"$T/q"
run_cm -b -x "$T/q" "$T/m"
expect_status 0 "quit stops before the bad line"
check "quit: no results" test ! -s "$T/out"
run_cm -b -c help "$T/m"
for c in estimator lambda gain average orders form show report source help quit; do
    check "help lists $c" grep -q "^$c" "$T/out"
done
run_cm -b -c "show params" -c quit "$T/m"
check "show params" grep -q '^estimator  lsef discrete' "$T/out"

# the report: thesis tables 4.1-4.3, three estimators side by side
"$SIM" -n 20 -s 4242 "$T/h" >/dev/null || exit 99
run_cm -b -c report "$T/h"
expect_status 0 report
for t in "Table 4.1" "Table 4.2" "Table 4.3" "SLS        GE      LSEF"; do
    check "report has '$t'" grep -qF "$t" "$T/out"
done
cp "$T/out" "$T/report"
je=$(sed -n 's/^# JE_kgm2: //p' "$T/h/truth.csv")
for i in 1 2 3; do
    v=$(je_of "$T/report" $i)
    name=$(echo "sls ge lsef" | cut -d' ' -f$i)
    # the simulated drive line has its crank mode at 800 Hz, the engine file says 670 (from
    # the thesis); a rigid model would see J_E 2.3 % low at the firing order
    check "$name: J_E $v within 3 % of crank + flywheel $je" near "$v" "$je" 0.03
done
for i in 1 2 3; do
    rsr=$(rsr_of "$T/report" $i) rsr0=$(rsr0_of "$T/report" $i)
    check "estimator $i: identified RSR $rsr % below the nominal model's $rsr0 %" below "$rsr" "$rsr0"
done
# the bundled healthy recording: every estimator within 3 % of the truth's J_E
run_cm -b -c report "$srcdir/data/healthy"
je=$(sed -n 's/^# JE_kgm2: //p' "$srcdir/data/healthy/truth.csv")
for i in 1 2 3; do
    v=$(je_of "$T/out" $i) rsr=$(rsr_of "$T/out" $i) rsr0=$(rsr0_of "$T/out" $i)
    check "data/healthy, estimator $i: J_E $v within 3 % of $je" near "$v" "$je" 0.03
    check "data/healthy, estimator $i: identified RSR $rsr % below the nominal's $rsr0 %" \
        below "$rsr" "$rsr0"
done
# the flexible crank told right: no tooth-pitch error, the engine file's mode the simulated
# one (800 Hz): J_E within 0.5 %; told it is rigid, 1.5 to 4 % low
"$SIM" -n 10 -s 4243 --pitch-error 0 "$T/f" >/dev/null || exit 99
sed 's/^crank_mode_Hz = .*/crank_mode_Hz = 800/' "$ENGINE" >"$T/f800.ini"
sed '/^crank_mode_Hz/d' "$ENGINE" >"$T/frigid.ini"
run_cm -b -e "$T/f800.ini" -c report "$T/f"
for i in 1 2 3; do
    v=$(je_of "$T/out" $i)
    check "crank mode 800 Hz, estimator $i: J_E $v within 0.5 % of $je" near "$v" "$je" 0.005
done
run_cm -b -e "$T/frigid.ini" -c report "$T/f"
v=$(je_of "$T/out" 1)
check "a rigid crank assumed: J_E $v 1.5 to 4 % low" \
    within "$v" "$(awk -v j="$je" 'BEGIN { print 0.96 * j }')" "$(awk -v j="$je" 'BEGIN { print 0.985 * j }')"
# a crank mode the analysis band reaches (150 Hz; order 12 is 240 Hz at 1200 rpm): the
# one-spring model does not hold there, so nothing is estimated, and each window says why
sed 's/^crank_mode_Hz = .*/crank_mode_Hz = 150/' "$ENGINE" >"$T/f150.ini"
run_cm -b -e "$T/f150.ini" -o "$T/f150.csv" "$T/f"
expect_status 0 "crank mode in the band: the run goes on"
expect_err "cycle 0: no identification: the analysis band reaches the crank's first mode" \
    "crank mode in the band: identification says why"
expect_err "cycle 0: no reconstruction: the analysis band reaches the crank's first mode" \
    "crank mode in the band: reconstruction says why"
check "crank mode in the band: no J_E printed" test -z "$(col "$T/f150.csv" JE_kgm2 1)"
# a healthy engine raises no identification flag
run_cm -b -o "$T/h.csv" "$T/h"
# (the column by its name: the last one is fault_label)
flagged() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "ident_flag") c = i }
    NR > 1 && c && $c == 1' "$1" | wc -l; }
check "healthy: rows to judge" test "$(rows "$T/h.csv")" -gt 0
check "healthy: no ident_flag" test "$(flagged "$T/h.csv")" -eq 0
# and an engine file whose J_E is 20 % off the engine's raises it in every window but the
# first (an on-line estimator's first window is unknown: -1)
sed 's/^inertia_kgm2 = .*/inertia_kgm2 = 4.8/' "$ENGINE" >"$T/je20.ini"
run_cm -b -e "$T/je20.ini" -o "$T/je20.csv" "$T/h"
check "J_E 20 % off: ident_flag in $(flagged "$T/je20.csv") of $(rows "$T/je20.csv") windows, want all but one" \
    test "$(flagged "$T/je20.csv")" -eq "$(($(rows "$T/je20.csv") - 1))"
# without pressures the report has no identification, only the reconstruction
rm "$T/h/pressure.csv"
run_cm -b -c report "$T/h"
expect_status 0 "report without pressures"
check "report without pressures: says so" grep -q 'no pressures: no identification' "$T/out"
check "report without pressures: table 5.1" grep -q 'Table 5.1' "$T/out"
# the mean speed needs no pressures: the mean of the results' rpm column (to 0.1 rpm, the
# report's one decimal)
mean_rpm=$(awk -F, 'NR > 1 { s += $2; n++ } END { if (n) printf "%.2f", s / n }' "$T/h.csv")
rep_rpm=$(sed -n 's/^mean speed \([0-9.]*\) rpm.*/\1/p' "$T/out")
check "report without pressures: mean speed $rep_rpm rpm, the results' $mean_rpm rpm" \
    within "$rep_rpm" "$(echo "$mean_rpm" | awk '{ print $1 - 0.06 }')" "$(echo "$mean_rpm" | awk '{ print $1 + 0.06 }')"
check "report without pressures: a speed, not 0" below 100 "$rep_rpm"
summary
