#!/bin/sh
# wheel.sh — the tooth wheel's pitch errors learned from commissioning runs at several
# operating points (crankmon-sim: one test bed, one wheel, seeds used nowhere else), then
# taken out of a recording none of them was: J_E and the residuals on data/healthy.
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:?}
"$SIM" -n 30 -s 6101 "$T/a" >/dev/null || exit 99
"$SIM" -n 30 -s 6102 --load 600 "$T/b" >/dev/null || exit 99
"$SIM" -n 30 -s 6103 --rpm 1500 "$T/c" >/dev/null || exit 99
run_cm -b -c "wheel learn $T/w.ini $T/a $T/b $T/c" -c quit "$T/a"
expect_status 0 "wheel learn from three points"
check "wheel learn says what it learned, on standard error" \
    grep -q "^crankmon: wheel learned from 3 operating points (90 cycles), saved to $T/w.ini" "$T/err"
check "wheel learn: nothing on standard output" test ! -s "$T/out"
check "the file holds every interval" test "$(grep -c '^t[0-9]* = ' "$T/w.ini")" -eq 118
# crankmon-sim's edges scatter by 0.005 deg: an interval by 0.005 sqrt(2) = 0.0071 deg
rms=$(sed -n 's/^rms_deg = //p' "$T/w.ini")
check "interval errors $rms deg rms, the simulated wheel's 0.0071 +- 25 %" within "$rms" 0.0053 0.0089
# the engine file says 670 Hz (from the thesis); the simulated drive line has 800
mode=$(sed -n 's/^mode_Hz = //p' "$T/w.ini")
check "the points show the crank mode $mode Hz, the simulated 800 +- 10 %" within "$mode" 720 880

je=$(sed -n 's/^# JE_kgm2: //p' "$srcdir/data/healthy/truth.csv")
run_cm -b -c report "$srcdir/data/healthy"
cp "$T/out" "$T/before"
run_cm -b --wheel "$T/w.ini" -c report "$srcdir/data/healthy"
expect_status 0 "--wheel"
for i in 1 2 3; do
    v0=$(je_of "$T/before" $i) v=$(je_of "$T/out" $i)
    # (over other seeds of the three points: -0.5 to +0.6 %)
    check "data/healthy with the wheel, estimator $i: J_E $v (was $v0) within 1 % of $je" \
        near "$v" "$je" 0.01
    r0=$(rsr_of "$T/before" $i) r=$(rsr_of "$T/out" $i)
    check "data/healthy with the wheel, estimator $i: velocity RSR $r % below half of $r0 %" \
        below "$r" "$(awk -v b="$r0" 'BEGIN { print 0.5 * b }')"
done
# the three estimators agree once the wheel is out (without: 3.97 to 4.02)
check "with the wheel the three J_E agree within 0.2 %" awk '/mean over windows/ {
    lo = $4; hi = $4; for (i = 5; i <= 6; i++) { if ($i < lo) lo = $i; if ($i > hi) hi = $i }
    exit !(hi - lo < 0.002 * lo) }' "$T/out"
t0=$(sed -n 's/.*torque RMS .* (RSR \([0-9.]*\) %).*/\1/p' "$T/before")
t1=$(sed -n 's/.*torque RMS .* (RSR \([0-9.]*\) %).*/\1/p' "$T/out")
check "speed alone, with the wheel: torque RSR $t1 % below $t0 %" below "$t1" "$t0"
# the same at the console's prompt: load, and off again
run_cm -b -c "wheel load $T/w.ini" -c "wheel off" -c report "$srcdir/data/healthy"
check "wheel off: as without" test "$(grep 'mean over windows' "$T/out")" = "$(grep 'mean over windows' "$T/before")"

run_cm -b --wheel "$T/w.ini" -c "show params" -c quit "$T/a"
check "show params: the wheel applied" grep -q "^wheel      applied: 118 intervals, $(printf %.4f "$rms") deg rms" "$T/out"

# the README's first session, on the bundled data: the wheel from the three commissioning
# points, calibration and baseline with it on data/healthy, then 3L found from speed alone
D=$srcdir/data
run_cm -b -c "wheel learn $T/bw.ini $D/healthy $D/commission-600Nm $D/commission-1500rpm" -c quit
expect_status 0 "bundled commissioning points: wheel learned"
run_cm -b --wheel "$T/bw.ini" -c "average 10" -c "calibrate save $T/bcal.ini" \
    -c "baseline learn 3" -c "baseline save $T/bbase.ini" -o /dev/null "$D/healthy"
expect_status 0 "bundled: calibration and baseline with the wheel"
run_cm -b --wheel "$T/bw.ini" -c "average 10" --calibration "$T/bcal.ini" \
    --baseline "$T/bbase.ini" -o "$T/b3L.csv" "$D/underfuel-3L"
check "bundled: 3L isolated in every window ($(col "$T/b3L.csv" fault 1) ...)" \
    test "$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "fault") c = i }
        NR > 1 { printf "%s ", $c }' "$T/b3L.csv")" = "3 3 3 "

# what it refuses
run_cm -b -c "wheel learn $T/w1.ini $T/a" "$T/a"
expect_status 65 "one point"
expect_err "wheel learn: FILE and two recordings at least" "one point"
run_cm -b -c "wheel learn $T/w2.ini $T/a $T/a" "$T/a"
expect_status 65 "the same recording twice"
expect_err "are the same recording: one operating point, not two" "the same recording twice"
cp -r "$T/a" "$T/a-copy"
run_cm -b -c "wheel learn $T/w2.ini $T/a $T/a-copy" "$T/a"
expect_status 65 "the same point twice"
expect_err "they must differ in load or speed" "the same point twice"
mkdir -p "$T/sp" && cp "$T/b/speed.csv" "$T/sp/"
run_cm -b -c "wheel learn $T/w3.ini $T/a $T/sp" "$T/a"
expect_status 65 "a point without pressures"
expect_err "wheel learn: $T/sp: no cycle with pressures" "a point without pressures"
check "nothing written when refused" test ! -e "$T/w1.ini" -a ! -e "$T/w2.ini" -a ! -e "$T/w3.ini"
sed 's/^t5 = .*/t5 = abc/' "$T/w.ini" >"$T/bad.ini"
run_cm -b --wheel "$T/bad.ini" "$T/a"
expect_status 65 "a bad wheel file"
expect_err "$T/bad.ini:$(grep -n '^t5 = ' "$T/bad.ini" | cut -d: -f1): t5: not a number" "bad value: FILE:LINE"
sed 's/^teeth = .*/teeth = 60/' "$T/w.ini" >"$T/bad.ini"
run_cm -b --wheel "$T/bad.ini" "$T/a"
expect_err "teeth: not the engine's number of teeth" "another wheel"
sed '/^t17 = /d' "$T/w.ini" >"$T/bad.ini"
run_cm -b --wheel "$T/bad.ini" "$T/a"
expect_err "t17: missing (errors t0 to t117 needed)" "a missing interval"
run_cm -b --wheel "$T/nonesuch.ini" "$T/a"
expect_status 66 "no wheel file"
sed 's/^mode_Hz = .*/mode_Hz = 3/' "$T/w.ini" >"$T/bad.ini"
run_cm -b --wheel "$T/bad.ini" "$T/a"
expect_err "mode_Hz: out of range (0, or 10 to 100000 Hz)" "a crank mode of 3 Hz"

# The crank as the commissioning finds it: a softer crank than the engine file says (a
# damper pulley and three throws, its first mode at 520 Hz against the file's 670). The
# wheel's points show the mode; it is used from then on, and show engine says where the
# figure comes from. J_E comes out nearer the truth with it than with the file's.
for p in "1 " "2 --load 600" "3 --rpm 1500 --load 800"; do
    set -- $p
    n=$1
    shift
    "$CRANKMON_SIM" -n 30 -s $((7300 + n)) --crank-hz 520 "$@" "$T/k$n" >/dev/null || exit 99
done
run_cm -b -c "wheel learn $T/wk.ini $T/k1 $T/k2 $T/k3" -c "show engine" -c quit "$T/k1"
expect_status 0 "wheel learn, crank at 520 Hz"
mode=$(sed -n 's/^mode_Hz = //p' "$T/wk.ini")
check "the points show the crank mode: $mode Hz (520)" within "$mode" 450 650
check "show engine: the learned mode in force, and where from" \
    grep -q "^crank      first mode against the flywheel $(printf %.0f "$mode") Hz (learned by wheel learn, $T/wk.ini)" "$T/out"
check "show engine: the engine file's figure beside it" grep -q "the engine file's crank_mode_Hz: 670 Hz" "$T/out"
run_cm -b --wheel "$T/wk.ini" -c "wheel off" -c "show engine" -c quit "$T/k1"
check "wheel off: the engine file's mode again" grep -q '^crank      first mode against the flywheel 670 Hz (engine file)' "$T/out"
# each window says how far it leans on the crank's model: the band's top, 12 orders at the
# window's speed, over the mode in force
run_cm -b --wheel "$T/wk.ini" -o "$T/k1.csv" "$T/k1"
bm=$(col "$T/k1.csv" band_mode_pct 1)
want=$(awk -v r="$(col "$T/k1.csv" rpm 1)" -v f="$mode" 'BEGIN { printf "%.2f", 100 * 12 * r / 60 / f }')
check "band_mode_pct $bm: 12 orders at the window's speed over $mode Hz ($want)" near "$bm" "$want" 0.002
run_cm -b -o "$T/k1f.csv" "$T/k1"
bm=$(col "$T/k1f.csv" band_mode_pct 1)
want=$(awk -v r="$(col "$T/k1f.csv" rpm 1)" 'BEGIN { printf "%.2f", 100 * 12 * r / 60 / 670 }')
check "band_mode_pct $bm without the wheel: over the engine file's 670 Hz ($want)" near "$bm" "$want" 0.002
je=$(sed -n 's/^# JE_kgm2: //p' "$T/k1/truth.csv")
run_cm -b --wheel "$T/wk.ini" -c report "$T/k1"
je_learned=$(je_of "$T/out" 1)
sed 's/^mode_Hz = .*/mode_Hz = 0/' "$T/wk.ini" >"$T/wk0.ini"
run_cm -b --wheel "$T/wk0.ini" -c report "$T/k1"
je_file=$(je_of "$T/out" 1)
check "J_E with the learned mode ($je_learned) within 1.5 % of $je" near "$je_learned" "$je" 0.015
check "J_E nearer the truth with the learned mode ($je_learned) than with the file's ($je_file)" \
    awk -v a="$je_learned" -v b="$je_file" -v t="$je" 'BEGIN { da = a - t; db = b - t; exit !(da * da < db * db) }'
# and the fault decision with it, commissioned on these points, at 1800 rpm (the band's top
# at 360 Hz, 65 % of the learned mode): a 10 % cut in 3L found in every window, a healthy
# run left alone
"$CRANKMON_SIM" -n 30 -s 7401 --crank-hz 520 --no-pressure "$T/kb" >/dev/null &&
    "$CRANKMON_SIM" -n 30 -s 7402 --crank-hz 520 --rpm 1800 --fuel 1,1,0.9,1,1,1 --no-pressure \
        "$T/kf" >/dev/null &&
    "$CRANKMON_SIM" -n 30 -s 7403 --crank-hz 520 --rpm 1800 --no-pressure "$T/kh" >/dev/null || exit 99
run_cm -b --wheel "$T/wk.ini" -c "average 10" -c "calibrate save $T/kc.ini $T/k2 $T/k3" -o /dev/null "$T/k1"
expect_status 0 "calibrate save with the learned mode"
run_cm -b --wheel "$T/wk.ini" --calibration "$T/kc.ini" -c "average 10" -c "baseline learn 3" \
    -c "baseline save $T/kbase.ini" -o /dev/null "$T/kb"
expect_status 0 "baseline learn with the learned mode"
for r in kf kh; do
    "$CRANKMON" -b --wheel "$T/wk.ini" --calibration "$T/kc.ini" --baseline "$T/kbase.ini" \
        -c "average 10" -o "$T/$r.csv" "$T/$r" 2>/dev/null
done
faults() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "fault") c = i } NR > 1 { printf "%s ", $c }' "$1"; }
check "1800 rpm, crank at 520 Hz: 3L -10 % found in every window ($(faults "$T/kf.csv"))" \
    test "$(faults "$T/kf.csv")" = "3 3 3 "
check "1800 rpm, crank at 520 Hz: healthy, no false alarm ($(faults "$T/kh.csv"))" \
    test "$(faults "$T/kh.csv")" = "0 0 0 "
summary
