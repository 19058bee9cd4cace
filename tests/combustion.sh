#!/bin/sh
# combustion.sh — the combustion model (crankmon-model(7)) from speed alone, across operating
# points. Commissioned once, as a technician does: the tooth wheel from three healthy runs
# with pressures (1200 rpm / 990 N m, 1200 / 600, 1500 / 800), the calibration and the
# combustion model on the first, the premixed share's law of the load from the other two,
# the baseline on a healthy speed-only run at 1200 / 990.
# Then judged on recordings made with seeds the commissioning never saw, at 1000 to 1800
# rpm and 500 to 990 N m, where crankmon-sim moves the start of combustion, the burn
# duration, the premixed share and the boost with the operating point. Windows of 10
# cycles. The truth file scores every figure; nothing here knows which cylinder is faulty
# but the checks.
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:?}
labels="1L 3R 3L 2R 2L 1R"
label() { echo "$labels" | cut -d' ' -f"$1"; }
fuel() { # fuel INDEX FACTOR: the fuel list with one cylinder changed
    awk -v i="$1" -v f="$2" 'BEGIN { for (k = 1; k <= 6; k++) printf "%s%s", (k > 1 ? "," : ""), (k == i ? f : 1) }'
}
faults() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "fault") c = i } NR > 1 { printf "%s ", $c }' "$1"; }

# --- commissioning ------------------------------------------------------------------------
"$SIM" -n 30 -s 6101 "$T/c1200" >/dev/null &
"$SIM" -n 30 -s 6102 --load 600 "$T/c600" >/dev/null &
wait
"$SIM" -n 30 -s 6103 --rpm 1500 --load 800 "$T/c1500" >/dev/null &
"$SIM" -n 30 -s 6104 --no-pressure "$T/b1200" >/dev/null &
wait
run_cm -b -c "wheel learn $T/w.ini $T/c1200 $T/c600 $T/c1500" -c quit
expect_status 0 "wheel learn"
run_cm -b --wheel "$T/w.ini" -c "average 10" -c "calibrate save $T/cal.ini $T/c600 $T/c1500" \
    -o /dev/null "$T/c1200"
expect_status 0 "calibrate save"
check "the calibration holds the combustion model" grep -q '^\[combustion\]' "$T/cal.ini"
# the learned model against the plant's own (crankmon-sim(1)): what the pressures say
check "polytropic exponent learned: $(sed -n 's/^n = //p' "$T/cal.ini") (1.34)" \
    within "$(sed -n 's/^n = //p' "$T/cal.ini")" 1.30 1.38
check "trapping learned: $(sed -n 's/^ivc_deg = //p' "$T/cal.ini") deg (-128)" \
    within "$(sed -n 's/^ivc_deg = //p' "$T/cal.ini")" -135 -121
check "exhaust opening learned: $(sed -n 's/^evo_deg = //p' "$T/cal.ini") deg (92)" \
    within "$(sed -n 's/^evo_deg = //p' "$T/cal.ini")" 85 99
check "the fit to the pressures: RSR $(sed -n 's/^fit_rsr = //p' "$T/cal.ini") % (<= 2)" \
    within "$(sed -n 's/^fit_rsr = //p' "$T/cal.ini")" 0 2
check "calibrate says what the model does from speed" sh -c "cat \"$T/out\" \"$T/err\" | grep -q \"combustion from speed on this run: IMEP off by\""
check "calibrate with a wheel: no word about a missing one" sh -c "! grep -q 'no tooth wheel' \"$T/err\""
# the premixed share's law: crankmon-sim's share is 0.30 + 0.15 (1 - load / 990 N m), so
# 0.36 at 1200 / 600 and 0.33 at 1500 / 800, where the heat a cylinder is 65 % and 86 % of
# the commissioning's: a slope of -0.17 to -0.21 per relative heat
bq=$(sed -n 's/^premixed_per_heat = //p' "$T/cal.ini")
check "premixed share's law learned: $bq per relative heat (-0.17 to -0.21)" within "$bq" -0.25 -0.13
check "calibrate says each other run's premixed share" \
    sh -c "grep -q 'c600: premixed 3[5-7] % at 6[0-9] % of the commissioning' \"$T/err\""
# the law's bad input: a clear message, nothing written
run_cm -b --wheel "$T/w.ini" -c "calibrate save $T/law.ini $T/b1200" -o /dev/null "$T/c1200"
expect_status 65 "calibrate with a speed-only other run"
expect_err "b1200: 0 cycles with pressures: the premixed share's law needs 3 at least" \
    "calibrate with a speed-only other run"
check "calibrate with a speed-only other run: nothing written" test ! -e "$T/law.ini"
run_cm -b --wheel "$T/w.ini" -c "calibrate save $T/law.ini $T/c1200" -o /dev/null "$T/c1200"
expect_status 65 "calibrate with itself as the other run"
expect_err "is the commissioning run itself: not another load" "calibrate with itself as the other run"
run_cm -b --wheel "$T/w.ini" -c "calibrate save $T/law.ini $T/c600 $T/c600" -o /dev/null "$T/c1200"
expect_status 65 "calibrate with one other run twice"
expect_err "are the same recording" "calibrate with one other run twice"
check "the law's bad input: nothing written" test ! -e "$T/law.ini"
run_cm -b -c "average 10" -c "calibrate save $T/cal-nowheel.ini" -o /dev/null "$T/c1200"
check "calibrate without a wheel: it learns, and says to learn one first" \
    sh -c "test -s \"$T/cal-nowheel.ini\" && grep -q 'no tooth wheel was loaded: .*learn one first' \"$T/err\""
run_cm -b --wheel "$T/w.ini" --calibration "$T/cal.ini" -c "average 10" -c "baseline learn 3" \
    -c "baseline save $T/base.ini" -o /dev/null "$T/b1200"
expect_status 0 "baseline learn"
check "the baseline is on IMEP" grep -q '^statistic = imep' "$T/base.ini"
check "the baseline learned 3 windows" grep -q '^windows = 3$' "$T/base.ini"
run_cm -b --wheel "$T/w.ini" --calibration "$T/cal.ini" -c "show params" -c quit
check "show params: the combustion model, commissioned, its share following the load" grep -q '^model      combustion, commissioned at 1200 rpm: .*premixed 30 %, following the load' "$T/out"
analyse() {
    "$CRANKMON" -b --wheel "$T/w.ini" --calibration "$T/cal.ini" --baseline "$T/base.ini" \
        -c "average 10" "$@"
}

# --- the operating points -----------------------------------------------------------------
# A sanitizer build runs half of them: it is ten times slower, and the numbers are the same.
points="1000:600 1200:990 1200:500 1500:800 1500:600 1800:990"
[ -n "${CM_SANITIZE:-}" ] && points="1000:600 1500:800 1800:990"
k=0
for p in $points; do
    rpm=${p%:*} load=${p#*:}
    k=$((k + 1))
    cut=$(((k - 1) % 6 + 1)) cut5=$(((k + 1) % 6 + 1)) mis=$(((k + 3) % 6 + 1))
    s=$((6200 + 10 * k))
    "$SIM" -n 30 -s $s --rpm $rpm --load $load --no-pressure "$T/h$k" >/dev/null &
    "$SIM" -n 30 -s $((s + 1)) --rpm $rpm --load $load --fuel "$(fuel $cut 0.9)" "$T/f$k" >/dev/null &
    wait
    "$SIM" -n 30 -s $((s + 2)) --rpm $rpm --load $load --fuel "$(fuel $cut5 0.95)" --no-pressure \
        "$T/g$k" >/dev/null &
    "$SIM" -n 30 -s $((s + 3)) --rpm $rpm --load $load --misfire "$(label $mis)" --no-pressure \
        "$T/m$k" >/dev/null &
    wait
    # the 10 % run has pressures: they score the exported traces below
    for r in h f g m; do analyse -o "$T/$r$k.csv" "$T/$r$k" 2>"$T/err$r$k"; done
    check "$rpm rpm, $load N m: healthy, no false alarm ($(faults "$T/h$k.csv"))" \
        test "$(faults "$T/h$k.csv")" = "0 0 0 "
    check "$rpm rpm, $load N m: $(label $cut) -10 % isolated in every window ($(faults "$T/f$k.csv"))" \
        test "$(faults "$T/f$k.csv")" = "$cut $cut $cut "
    check "$rpm rpm, $load N m: misfire in $(label $mis) isolated in every window ($(faults "$T/m$k.csv"))" \
        test "$(faults "$T/m$k.csv")" = "$mis $mis $mis "
    echo "$cut5 $(faults "$T/g$k.csv")" >>"$T/g.all"
    echo "$k $cut" >>"$T/cuts"
done
# 5 % under-fuelling: isolated in at least 95 % of the windows, over all points
right=$(awk '{ for (i = 2; i <= NF; i++) if ($i == $1) n++ } END { print n + 0 }' "$T/g.all")
total=$(awk '{ n += NF - 1 } END { print n }' "$T/g.all")
check "5 % under-fuelling isolated in $right of $total windows (>= 95 %)" \
    test $((100 * right)) -ge $((95 * total))

# --- the numbers, against the truth -------------------------------------------------------
# score FILE TRUTH CUT: for every window and cylinder the relative IMEP and peak errors and
# the angle and CA50 errors [deg] against the truth's mean over the window's cycles, one line
# each: "imep|imepcut|pmax|thpk|ca50 VALUE"; the under-fuelled cylinder's IMEP apart
score() {
    awk -F, -v tf="$2" -v cut="$3" '
        BEGIN { while ((getline l < tf) > 0) if (l ~ /^[0-9]/) { split(l, f, ","); w = int(f[1] / 10)
                  ti[w, f[2]] += f[8] / 10; tp[w, f[2]] += f[6] / 10; ta[w, f[2]] += f[7] / 10
                  tc[w, f[2]] += f[9] / 10 } }
        function abs(x) { return x < 0 ? -x : x }
        NR == 1 { for (k = 1; k <= NF; k++) col[$k] = k; next }
        { w = int($1 / 10)
          for (c = 1; c <= 6; c++) {
              print (c == cut ? "imepcut " : "imep ") abs($col["imep" c "_MPa"] / ti[w, c] - 1)
              print "pmax " abs($col["pmax" c "_MPa"] / tp[w, c] - 1)
              print "thpk " abs($col["thpk" c "_deg"] - ta[w, c])
              print "ca50 " abs($col["ca50" c "_deg"] - tc[w, c]) } }' "$1"
}
while read -r k cut; do
    score "$T/h$k.csv" "$T/h$k/truth.csv" 0
    score "$T/f$k.csv" "$T/f$k/truth.csv" "$cut"
done <"$T/cuts" >"$T/scores"
# stat NAME: "median max" of that figure over every window and cylinder
stat() {
    awk -v n="$1" '$1 == n { print $2 }' "$T/scores" | sort -g |
        awk '{ v[NR] = $1 } END { printf "%.4f %.4f\n", v[int((NR + 1) / 2)], v[NR] }'
}
for f in imep imepcut pmax thpk ca50; do
    set -- $(stat $f)
    eval "${f}_med=$1 ${f}_max=$2"
done
echo "IMEP: median $imep_med, max $imep_max (relative); the under-fuelled cylinder's: median $imepcut_med, max $imepcut_max"
echo "peak: median $pmax_med, max $pmax_max (relative); its angle: median $thpk_med, max $thpk_max deg"
echo "CA50: median $ca50_med, max $ca50_max deg"
# The issue's targets, for every window and cylinder: IMEP 3 %, peak 3 %, angle 1.5 deg,
# CA50 2 deg (measured: IMEP 1.9 %, the under-fuelled cylinder's 2.1 %, peak 2.6 %, angle
# 0.83 deg, CA50 1.65 deg; with the premixed share held at the commissioning's, IMEP 3.1 %
# and peak 3.0 %, at part load, where the share has moved furthest from it).
check "IMEP of every cylinder: median $imep_med, max $imep_max <= 0.03" \
    awk -v b="$imep_max" 'BEGIN { exit !(b <= 0.03) }'
check "IMEP of the under-fuelled cylinder: median $imepcut_med, max $imepcut_max <= 0.03" \
    awk -v b="$imepcut_max" 'BEGIN { exit !(b <= 0.03) }'
check "peak pressure: median $pmax_med, max $pmax_max <= 0.03" \
    awk -v b="$pmax_max" 'BEGIN { exit !(b <= 0.03) }'
check "peak angle: median $thpk_med, max $thpk_max <= 1.5 deg" \
    awk -v b="$thpk_max" 'BEGIN { exit !(b <= 1.5) }'
check "CA50: median $ca50_med, max $ca50_max <= 2 deg" \
    awk -v b="$ca50_max" 'BEGIN { exit !(b <= 2) }'
# each cylinder its own peak angle (the thesis's template gives one for the engine)
angles=$(for c in 1 2 3 4 5 6; do col "$T/h1.csv" "thpk${c}_deg" 1; done | sort -u | wc -l)
check "each cylinder its own peak angle ($angles distinct of 6)" test "$angles" -gt 1

# --- the columns, and what the model says of itself ---------------------------------------
hdr=$(head -1 "$T/h1.csv")
check "ca50 columns right after the IMEP columns" \
    sh -c "echo '$hdr' | grep -q 'imep6_MPa,ca501_deg,ca502_deg,ca503_deg,ca504_deg,ca505_deg,ca506_deg,model,timing_flag,pman_MPa,band_mode_pct,fault,fault_label,judgement,calibrated$'"
check "the model column says combustion" test "$(col "$T/h1.csv" model 1)" = combustion
check "commissioned: the window is judged (healthy) and calibrated" \
    test "$(col "$T/h1.csv" judgement 1) $(col "$T/h1.csv" calibrated 1)" = "healthy 1"
check "the timing fit converged (timing_flag 0)" test "$(col "$T/h1.csv" timing_flag 1)" = 0
run_cm -b --wheel "$T/w.ini" --calibration "$T/cal.ini" -c "average 10" -c "model thesis" -o "$T/th.csv" "$T/h1"
check "model thesis: the template's figures, no CA50" \
    test "$(col "$T/th.csv" model 1),$(col "$T/th.csv" ca501_deg 1)" = "thesis,"
run_cm -b -c "model combustion" -o "$T/nc.csv" "$T/h1"
check "not commissioned: the template serves, and says so" test "$(col "$T/nc.csv" model 1)" = thesis
run_cm -b -c "model combustion" -c "show params" -c quit "$T/h1"
check "show params: not commissioned" grep -q 'combustion, not commissioned' "$T/out"
run_cm -b -c "model diesel" "$T/h1"
expect_status 65 "model diesel"
expect_err "model: 'diesel' is not thesis or combustion" "model diesel"

# the report: Table 5.1 with the thesis's template, then the combustion model's table
analyse -c report "$T/f1" >"$T/rep" 2>"$T/err"
check "report: Table 5.1 and the combustion model's table" \
    sh -c "grep -q 'Table 5.1' '$T/rep' && grep -q 'Combustion model from speed alone (3 windows' '$T/rep'"
check "report: the combustion model's decision names $(label 1) in 3 windows" \
    grep -q "decision on IMEP: healthy in 0 windows, $(label 1) faulty in 3" "$T/rep"

# export pressure: the combustion model's traces, read back by the recording reader
analyse -c "export pressure $T/p.csv" -o /dev/null "$T/f1" 2>"$T/err"
mkdir -p "$T/back" && cp "$T/f1/speed.csv" "$T/back/" && cp "$T/p.csv" "$T/back/pressure.csv"
run_cm -b -o /dev/null "$T/back"
expect_status 0 "the exported pressures read back"
# their peak against the truth's, 10 % run, last window: within 5 %
pk=$(awk -F, '/^[0-9]/ && $1 == 29 && $3 > m { m = $3 } END { print m }' "$T/p.csv")
tpk=$(awk -F, '/^[0-9]/ && $1 == 29 && $2 == 1 { print $6 }' "$T/f1/truth.csv")
check "exported pressure of cylinder 1: peak $pk MPa against $tpk" near "$pk" "$tpk" 0.05

# --- bad commissioning runs: a clear message, nothing learned -----------------------------
run_cm -b -c "calibrate save $T/no.ini" -o /dev/null "$T/h1"
expect_status 65 "calibrate on a speed-only run"
check "calibrate on a speed-only run: nothing written" test ! -e "$T/no.ini"
mkdir -p "$T/short"
head -n $((6 + 118 * 2)) "$T/c1200/speed.csv" >"$T/short/speed.csv"
head -n $((2 + 720 * 2)) "$T/c1200/pressure.csv" >"$T/short/pressure.csv"
run_cm -b -c "calibrate save $T/short.ini" -o /dev/null "$T/short"
expect_status 65 "calibrate on two cycles"
expect_err "cycles with pressures: the combustion model needs 3 at least" "calibrate on two cycles"
check "calibrate on two cycles: nothing written" test ! -e "$T/short.ini"
# pressures that are no engine's: a flat 1 MPa in every cylinder
mkdir -p "$T/flat" && cp "$T/c1200/speed.csv" "$T/flat/"
awk -F, 'BEGIN { OFS = "," } /^[0-9]/ { for (i = 3; i <= NF; i++) $i = "1.0000" } { print }' \
    "$T/c1200/pressure.csv" >"$T/flat/pressure.csv"
run_cm -b -c "calibrate save $T/flat.ini" -o /dev/null "$T/flat"
expect_status 65 "calibrate on flat pressures"
check "calibrate on flat pressures: a reason ($(head -c 200 "$T/err"))" grep -q 'calibrate: ' "$T/err"
check "calibrate on flat pressures: nothing written" test ! -e "$T/flat.ini"
# a calibration file whose combustion section is cut short is refused, naming the key
sed '/^heat_J/d' "$T/cal.ini" >"$T/cut.ini"
run_cm -b --calibration "$T/cut.ini" -o /dev/null "$T/h1"
expect_status 65 "calibration without heat_J"
expect_err "[combustion] heat_J: missing" "calibration without heat_J"
sed 's/^n = .*/n = 2.5/' "$T/cal.ini" >"$T/badn.ini"
run_cm -b --calibration "$T/badn.ini" -o /dev/null "$T/h1"
expect_status 65 "calibration with n = 2.5"
expect_err "n: out of range (1.05 to 1.6)" "calibration with n = 2.5"
summary
