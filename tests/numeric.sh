#!/bin/sh
# numeric.sh — numerical faults are reported, never printed as numbers: a window with no
# excitation, a diverging estimator; an engine with a singular template matrix is refused.
. "$srcdir/tests/lib.sh"
# no_numbers FILE: no nan or inf anywhere in the results
no_numbers() { ! grep -qiE 'nan|inf' "$1"; }

# a recording whose speed does not fluctuate and whose pressures are constant
mkdir -p "$T/flat"
awk 'BEGIN { print "# engine: ddc-6v92ta"; print "# clock_hz: 10000000"; print "cycle,tooth,ticks";
             for (c = 0; c < 3; c++) for (k = 0; k < 118; k++) print c "," k ",4237" }' >"$T/flat/speed.csv"
awk 'BEGIN { print "cycle,theta_deg,p1_MPa,p2_MPa,p3_MPa,p4_MPa,p5_MPa,p6_MPa";
             for (c = 0; c < 3; c++) for (j = 0; j < 720; j++) printf "%d,%.1f,1,1,1,1,1,1\n", c, j / 2 }' >"$T/flat/pressure.csv"
run_cm -b -o "$T/flat.csv" "$T/flat"
expect_status 0 "no excitation: the run goes on"
expect_rows "$T/flat.csv" 3 "no excitation"
expect_err "no identification: no excitation: the speed does not fluctuate" "no excitation"
check "no excitation: J_E empty, not a number" test -z "$(col "$T/flat.csv" JE_kgm2 2)"
check "no excitation: dP empty" test -z "$(col "$T/flat.csv" dP1 2)"
check "no excitation: no nan or inf" no_numbers "$T/flat.csv"
run_cm -b -c "estimator sls" -o "$T/flat2.csv" "$T/flat"
check "sls, no excitation: no nan or inf" no_numbers "$T/flat2.csv"

# a gradient estimator that diverges: reported, reset, never printed
"$MKREC" "$T/m" "$ENGINE" 4 ticks 1e9 >/dev/null || exit 99
run_cm -b -c "estimator ge plain" -c "gain 1e9" -o "$T/div.csv" "$T/m"
expect_status 0 "diverging estimator: the run goes on"
expect_err "no identification: the estimate diverged" "diverging estimator"
check "diverging estimator: no nan or inf" no_numbers "$T/div.csv"
check "diverging estimator: the reconstruction goes on" test -n "$(col "$T/div.csv" dP1 4)"

# a singular template matrix: two cylinders at the same phase cannot be told apart; such an
# engine is refused when its file is loaded, naming the key (crankmon-engine(5))
sed 's/^phase_deg = .*/phase_deg = 0, 0, 120, 176.5, 240, 296.5/' "$ENGINE" >"$T/same.ini"
sed 's/^# engine: .*/# engine: same/' "$T/m/speed.csv" >"$T/m/s" && mv "$T/m/s" "$T/m/speed.csv"
run_cm -b -e "$T/same.ini" -o "$T/sing.csv" "$T/m"
expect_status 78 "singular template: refused at load"
expect_err "same.ini:$(grep -n '^phase_deg' "$T/same.ini" | cut -d: -f1): phase_deg: the cylinders' template torques cannot be told apart" "singular"
check "singular template: no results file" test ! -s "$T/sing.csv"
summary
