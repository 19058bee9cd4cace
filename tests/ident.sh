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
jf=$(sed -n 's/^# JE_firing_kgm2: //p' "$T/h/truth.csv")
for i in 1 2 3; do
    v=$(awk -v i=$i '/mean over windows/ { print $(3 + i) }' "$T/report")
    name=$(echo "sls ge lsef" | cut -d' ' -f$i)
    # the rigid-body J_E the flywheel shows at the firing order is the identifiable one;
    # against crank + flywheel the flexible coupling (800 Hz) costs 2.5 %
    check "$name: J_E $v within 3 % of the firing-order inertia $jf" \
        within "$v" "$(awk -v j="$jf" 'BEGIN { print 0.97 * j }')" "$(awk -v j="$jf" 'BEGIN { print 1.03 * j }')"
    check "$name: J_E $v within 5 % of crank + flywheel $je" \
        within "$v" "$(awk -v j="$je" 'BEGIN { print 0.95 * j }')" "$(awk -v j="$je" 'BEGIN { print 1.05 * j }')"
done
for i in 1 3; do
    rsr=$(awk -v i=$i '/^  RSR/ { print $(2 + i) }' "$T/report")
    rsr0=$(awk -v i=$i '/nominal model RSR/ { print $(4 + i) }' "$T/report")
    check "estimator $i: identified RSR $rsr % below the nominal model's $rsr0 %" \
        awk -v a="$rsr" -v b="$rsr0" 'BEGIN { exit !(a < b) }'
done
# a healthy engine raises no identification flag
run_cm -b -o "$T/h.csv" "$T/h"
check "healthy: no ident_flag" test "$(awk -F, 'NR > 1 && $NF == 1' "$T/h.csv" | wc -l)" -eq 0
# without pressures the report has no identification, only the reconstruction
rm "$T/h/pressure.csv"
run_cm -b -c report "$T/h"
expect_status 0 "report without pressures"
check "report without pressures: says so" grep -q 'no pressures: no identification' "$T/out"
check "report without pressures: table 5.1" grep -q 'Table 5.1' "$T/out"
summary
