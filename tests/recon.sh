#!/bin/sh
# recon.sh — cylinder pressure and fault isolation from speed alone (thesis ch. 5), on
# crankmon-sim recordings made here with seeds used nowhere else, windows of 10 cycles,
# after a commissioning run that learns the drive-line calibration and the baseline.
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:?}
# The thesis's template cannot follow combustion that moves with the operating point (that
# is what the combustion model is for: tests/combustion.sh); these recordings hold it where
# it is at 1200 rpm and 990 N m, as the test cell of the thesis's own figures did.
sim() { "$SIM" --soc-advance 0 --delay-load 0 --burn-load 0 --boost-load 1 "$@"; }
labels="1L 3R 3L 2R 2L 1R"
label() { echo "$labels" | cut -d' ' -f"$1"; }
fuel() { # fuel INDEX FACTOR: the fuel list with one cylinder changed
    awk -v i="$1" -v f="$2" 'BEGIN { for (k = 1; k <= 6; k++) printf "%s%s", (k > 1 ? "," : ""), (k == i ? f : 1) }'
}
# faults FILE: the fault column of every row, space separated
faults() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "fault") c = i } NR > 1 { printf "%s ", $c }' "$1"; }

# commissioning: a healthy run with pressures teaches the drive line and the baseline
sim -n 100 -s 5101 "$T/comm" >/dev/null || exit 99
# (this test is the thesis's template model; tests/combustion.sh is the combustion model's)
run_cm -b -c "model thesis" -c "average 10" -c "calibrate save $T/cal.ini" -c "baseline learn 10" \
    -c "baseline save $T/base.ini" -o /dev/null "$T/comm"
expect_status 0 "commissioning"
check "commissioning: news but no complaint ($(head -c 300 "$T/err"))" \
    test -z "$(grep -v '^crankmon: \(baseline\|calibration learned\|  \|no fault found in \|no fault judged in \)' "$T/err")"
check "commissioning: the baseline was saved" grep -q "^crankmon: baseline saved to $T/base.ini" "$T/err"
check "calibration written" grep -q '^h6 = ' "$T/cal.ini"
check "baseline written" grep -q '^mu = ' "$T/base.ini"
check "calibration says what it changed, on standard error" \
    grep -q '^crankmon:   on this recording: torque RSR .* -> .*pressure RSR' "$T/err"
check "calibration: standard output holds only data" test ! -s "$T/out"
check "calibration measures the template's IMEP" grep -q '^imep_gain = 1\.[0-9]' "$T/cal.ini"
analyse() { "$CRANKMON" -b -c "model thesis" -c "average 10" --calibration "$T/cal.ini" --baseline "$T/base.ini" "$@"; }

# each cylinder 10 % under-fuelled: isolated in every window; the reconstruction against
# the measured pressures (used only to score it): pressure RSR <= 10 %, peak within 5 %,
# its angle within 2 degrees of the truth
for i in 1 2 3 4 5 6; do
    sim -n 30 -s $((5110 + i)) --fuel "$(fuel $i 0.9)" "$T/f$i" >/dev/null || exit 99
    analyse -o "$T/f$i.csv" "$T/f$i" 2>"$T/err"
    check "$(label $i) -10 %: isolated in every window ($(faults "$T/f$i.csv"))" \
        test "$(faults "$T/f$i.csv")" = "$i $i $i "
    awk -F, -v tf="$T/f$i/truth.csv" '
        BEGIN { while ((getline l < tf) > 0) if (l ~ /^[0-9]/) { split(l, f, ","); w = int(f[1] / 10);
                  tp[w, f[2]] += f[6] / 10; ta[w, f[2]] += f[7] / 10 } }
        NR == 1 { for (k = 1; k <= NF; k++) col[$k] = k; next }
        { w = int($1 / 10); if ($col["p_rsr"] > 10) { bad++; print "p_rsr " $col["p_rsr"] > "/dev/stderr" }
          for (c = 1; c <= 6; c++) {
              pk = $col["pmax" c "_MPa"]; an = $col["thpk" c "_deg"]
              e = (pk - tp[w, c]) / tp[w, c]; if (e < 0) e = -e
              d = an - ta[w, c]; if (d < 0) d = -d
              if (e > 0.05 || d > 2) { bad++; print "cyl " c ": peak " pk " vs " tp[w, c] ", angle " an " vs " ta[w, c] > "/dev/stderr" }
              n++ } }
        END { exit !(n == 18 && bad == 0) }' "$T/f$i.csv"
    check "$(label $i) -10 %: pressure RSR <= 10 %, peaks within 5 %, angles within 2 deg" test $? -eq 0
done

# imep_within FILE TRUTH TOL: every cylinder's IMEP in every window within TOL (relative)
# of the truth's mean over the window's cycles
imep_within() {
    awk -F, -v tf="$2" -v tol="$3" '
        BEGIN { while ((getline l < tf) > 0) if (l ~ /^[0-9]/) { split(l, f, ",");
                  w = int(f[1] / 10); ti[w, f[2]] += f[8] / 10 } }
        NR == 1 { for (k = 1; k <= NF; k++) col[$k] = k; next }
        { w = int($1 / 10); for (c = 1; c <= 6; c++) { v = $col["imep" c "_MPa"]; n++
              e = (v - ti[w, c]) / ti[w, c]; if (e < 0) e = -e
              if (e > tol) { bad++; print "cyl " c ": IMEP " v " vs " ti[w, c] > "/dev/stderr" } } }
        END { exit !(n == 18 && bad == 0) }' "$1"
}
# the healthy engine is healthy, at the commissioning speed and away from it; its IMEP,
# through the calibration's IMEP gain, within 5 %
for rpm in 1200 1000 1500 1800; do
    sim -n 30 -s $((5120 + rpm)) --rpm $rpm "$T/h$rpm" >/dev/null || exit 99
    analyse -o "$T/h$rpm.csv" "$T/h$rpm" 2>"$T/err"
    check "healthy at $rpm rpm: no false alarm ($(faults "$T/h$rpm.csv"))" \
        test "$(faults "$T/h$rpm.csv")" = "0 0 0 "
    check "healthy at $rpm rpm: every IMEP within 5 % of the truth" \
        imep_within "$T/h$rpm.csv" "$T/h$rpm/truth.csv" 0.05
done

# a misfire in any cylinder: isolated in every window
for i in 1 2 3 4 5 6; do
    sim -n 20 -s $((5130 + i)) --misfire "$(label $i)" "$T/m$i" >/dev/null || exit 99
    analyse -o "$T/m$i.csv" "$T/m$i" 2>"$T/err"
    check "misfire in $(label $i): isolated in every window ($(faults "$T/m$i.csv"))" \
        test "$(faults "$T/m$i.csv")" = "$i $i "
done

# 5 % under-fuelled: a 5 % fuel cut moves a cylinder's dP by about 1.7 %, inside the 1 %
# floor that the default baseline adds for other operating points (a 2-sigma limit at 2 %).
# At the operating point the baseline was learned at, a technician narrows the floor to
# what one operating point shows (0.3 %): then it is isolated in most windows.
right=0 total=0
for i in 2 3 6; do
    sim -n 30 -s $((5140 + i)) --fuel "$(fuel $i 0.95)" "$T/g$i" >/dev/null || exit 99
    analyse -c "baseline floor 0.003" -o "$T/g$i.csv" "$T/g$i" 2>"$T/err"
    for f in $(faults "$T/g$i.csv"); do
        total=$((total + 1))
        [ "$f" = "$i" ] && right=$((right + 1))
    done
done
check "5 % under-fuelling isolated in most windows ($right of $total)" test $((2 * right)) -gt $total
analyse -c "baseline floor 0.003" -o "$T/h1200n.csv" "$T/h1200" 2>"$T/err"
check "floor 0.3 %: still no false alarm at 1200 rpm ($(faults "$T/h1200n.csv"))" \
    test "$(faults "$T/h1200n.csv")" = "0 0 0 "

# speed alone: without pressure.csv the reconstruction and the decision are the same
mkdir -p "$T/sp" && cp "$T/f3/speed.csv" "$T/sp/"
analyse -o "$T/sp.csv" "$T/sp" 2>"$T/err"
cut -d, -f19-50 "$T/f3.csv" | sed 's/^[^,]*,//' >"$T/a"
cut -d, -f19-50 "$T/sp.csv" | sed 's/^[^,]*,//' >"$T/b"
check "pressure.csv is not an input: same dP, peaks and faults without it" cmp -s "$T/a" "$T/b"
check "speed only: no pressure errors" test -z "$(col "$T/sp.csv" p_rsr 1)"

# export pressure: readable back as a recording's pressure.csv
analyse -c "export pressure $T/rec.csv" -o /dev/null "$T/f3" 2>"$T/err"
mkdir -p "$T/back" && cp "$T/f3/speed.csv" "$T/back/" && cp "$T/rec.csv" "$T/back/pressure.csv"
check "export pressure: no temporary file left" test ! -e "$T/rec.csv.tmp"
run_cm -b -o "$T/back.csv" "$T/back"
expect_status 0 "the exported pressures read back"
check "exported pressures: every window's cycle has them" test "$(grep -c '^[0-9]*,0.0,' "$T/rec.csv")" -eq 3

# the per-cylinder refinement is kept only where it is worth its parameters: on this
# engine one template fits every cylinder, and the results stay those of the linear fit
analyse -c "template refine on" -o "$T/f3r.csv" "$T/f3" 2>"$T/err"
cut -d, -f19-50 "$T/f3.csv" >"$T/f3.cut"
cut -d, -f19-50 "$T/f3r.csv" >"$T/f3r.cut"
check "template refine on: the same dP and faults as the linear fit" cmp -s "$T/f3.cut" "$T/f3r.cut"

# the report adds table 5.1
analyse -c report "$T/f2" >"$T/rep" 2>"$T/err"
check "report: table 5.1" grep -q 'Table 5.1' "$T/rep"
check "report: 3R faulty in 3 windows" grep -q '3R faulty in 3' "$T/rep"

# what fails, says why
run_cm -b -c "calibrate save $T/x.ini" "$T/sp"
expect_status 65 "calibrate without pressures"
expect_err "calibrate: no window with pressures" "calibrate without pressures"
run_cm -b -c "baseline learn 50" -c "baseline save $T/x.ini" -o /dev/null "$T/sp"
expect_status 65 "baseline save when the run is too short"
expect_err "baseline not saved: the run ended before it was learned" "baseline too short"
run_cm -b --baseline "$T/nonesuch.ini" "$T/sp"
expect_status 66 "missing baseline file"
sed 's/^mu = .*/mu = 1, 1/' "$T/base.ini" >"$T/bad.ini"
run_cm -b --baseline "$T/bad.ini" "$T/sp"
expect_status 65 "bad baseline file"
expect_err "mu, sd: need 6 values each" "bad baseline file"
sed 's/^h3 = .*/h3 = 1/' "$T/cal.ini" >"$T/badcal.ini"
run_cm -b --calibration "$T/badcal.ini" "$T/sp"
expect_status 65 "bad calibration file"
expect_err "h3: needs two numbers" "bad calibration file"
sed 's/^imep_gain = .*/imep_gain = 12/' "$T/cal.ini" >"$T/badcal.ini"
run_cm -b --calibration "$T/badcal.ini" "$T/sp"
expect_status 65 "calibration with a bad IMEP gain"
expect_err "imep_gain: out of range (0.2 to 5)" "calibration with a bad IMEP gain"
# a calibration without an IMEP gain (an older file) still loads: the template's IMEP
sed '/^imep_gain/d' "$T/cal.ini" >"$T/oldcal.ini"
run_cm -b -c "model thesis" --calibration "$T/oldcal.ini" -o "$T/old.csv" "$T/h1200"
expect_status 0 "calibration without an IMEP gain"
check "without the IMEP gain the template's IMEP is lower" \
    awk -v a="$(col "$T/old.csv" imep1_MPa 1)" -v b="$(col "$T/h1200.csv" imep1_MPa 1)" \
    'BEGIN { exit !(a > 0 && a < 0.9 * b) }'
run_cm -b -c "template w -1" "$T/sp"
expect_status 65 "template w -1"
expect_err "template: w in (0, 100]" "template w -1"
if grep -qF "template: template:" "$T/err"; then bad "template w -1: said twice: $(cat "$T/err")"; else ok; fi
run_cm -b -c "threshold 0" "$T/sp"
expect_status 65 "threshold 0"
expect_err "threshold: k must be above 0" "threshold 0"
if grep -qF "threshold: threshold:" "$T/err"; then bad "threshold 0: said twice: $(cat "$T/err")"; else ok; fi
summary
