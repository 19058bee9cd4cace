#!/bin/sh
# sim.sh — crankmon-sim, the simulated test cell: reproducible, its truth matches its files,
# a fuel cut shows in the IMEP, and in the rigid limit it agrees with crankmon's model.
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:-$(dirname "$CRANKMON")/crankmon-sim}

# same seed, same bytes; another seed, other bytes
"$SIM" -n 3 -s 7 "$T/a" && "$SIM" -n 3 -s 7 "$T/b" && "$SIM" -n 3 -s 8 "$T/c" || exit 99
for f in speed.csv pressure.csv truth.csv; do
    check "same seed: identical $f" cmp -s "$T/a/$f" "$T/b/$f"
done
check "another seed: other speeds" sh -c "! cmp -s '$T/a/speed.csv' '$T/c/speed.csv'"

# crankmon reads it without a complaint, a row a cycle
run_cm -b -o "$T/a.csv" "$T/a"
expect_status 0 "crankmon reads the simulated recording"
check "no messages reading it: $(head -c 200 "$T/err")" quiet
expect_rows "$T/a.csv" 3 "simulated recording"
check "118 teeth a cycle" test "$(grep -c '^1,' "$T/a/speed.csv")" -eq 118
check "720 pressure points a cycle" test "$(grep -c '^1,' "$T/a/pressure.csv")" -eq 720

# the truth matches the files: without transducer noise, the written peak of each cylinder
# and cycle is the truth's peak (to the 0.1 kPa written), at the truth's angle
"$SIM" -n 4 -s 3 --pressure-noise 0 "$T/t" || exit 99
awk -F, -v phases="0,56.5,120,176.5,240,296.5" '
    BEGIN { split(phases, ph, ",") }
    FNR == 1 { file++ }
    file == 1 && /^[0-9]/ { for (i = 1; i <= 6; i++) if (!(($1, i) in pk) || $(i + 2) > pk[$1, i]) { pk[$1, i] = $(i + 2); at[$1, i] = $2 - ph[i] } }
    file == 2 && /^[0-9]/ { n++; if (pk[$1, $2] + 0 != $6 + 0 || at[$1, $2] + 0 != $7 + 0) { bad++; print "cycle " $1 " cyl " $2 ": written " pk[$1, $2] " at " at[$1, $2] ", truth " $6 " at " $7 > "/dev/stderr" } }
    END { exit !(n == 24 && bad == 0) }' "$T/t/pressure.csv" "$T/t/truth.csv"
check "written peaks and angles equal the truth's (24 of 24)" test $? -eq 0

# calibration: the 6V-92TA at 1200 rpm and 990 N m peaks near 11 MPa, IMEP about 0.8 MPa
pk=$(awk -F, '/^[0-9]/ { s += $6; n++ } END { print s / n }' "$T/t/truth.csv")
imep=$(awk -F, '/^[0-9]/ { s += $8; n++ } END { print s / n }' "$T/t/truth.csv")
check "mean peak pressure $pk MPa in 10.5 to 11.5" within "$pk" 10.5 11.5
check "mean IMEP $imep MPa in 0.75 to 0.85" within "$imep" 0.75 0.85
check "true J_E in the truth" grep -q '^# JE_kgm2: 4.004$' "$T/t/truth.csv"
# the default drive line at the firing frequency (120 Hz): the 800 Hz crank mode takes
# (120/800)^2 = 2.25 % off (3.914), the 12 Hz shaft to the dynamometer k2 / w^2 = 0.009 more
jf=$(sed -n 's/^# JE_firing_kgm2: //p' "$T/t/truth.csv")
check "the firing-frequency J_E $jf is 3.905 (0.2 %)" near "$jf" 3.905 0.002

# a 10 % fuel cut in 3L lowers its IMEP by 8 to 12 %, and leaves the others within 2 %
"$SIM" -n 10 -s 5 "$T/h" && "$SIM" -n 10 -s 5 --fuel 1,1,0.9,1,1,1 "$T/f" || exit 99
mean_imep() { awk -F, -v c="$2" '/^[0-9]/ && $2 == c { s += $8; n++ } END { print s / n }' "$1"; }
drop=$(awk -v h="$(mean_imep "$T/h/truth.csv" 3)" -v f="$(mean_imep "$T/f/truth.csv" 3)" 'BEGIN { print 100 * (h - f) / h }')
check "10 % fuel cut: IMEP of 3L down $drop % (8 to 12)" within "$drop" 8 12
d1=$(awk -v h="$(mean_imep "$T/h/truth.csv" 1)" -v f="$(mean_imep "$T/f/truth.csv" 1)" 'BEGIN { d = 100 * (h - f) / h; print d < 0 ? -d : d }')
check "10 % fuel cut in 3L: IMEP of 1L changes $d1 % (< 2)" within "$d1" 0 2
check "fuel factor 0.9 in the truth" test "$(awk -F, '/^[0-9]/ && $2 == 3 && $4 < 0.95' "$T/f/truth.csv" | wc -l)" -ge 8

# a misfire: no fuel, no combustion
"$SIM" -n 2 --misfire 2R "$T/m" || exit 99
check "misfire: fuel 0 for 2R" test "$(awk -F, '/^[0-9]/ && $3 == "2R" && $4 == 0' "$T/m/truth.csv" | wc -l)" -eq 2
check "misfire: 2R peak 6 to 8.5 MPa (compression only)" test "$(awk -F, '/^[0-9]/ && $3 == "2R" && $6 > 6 && $6 < 8.5' "$T/m/truth.csv" | wc -l)" -eq 2

# the rigid limit: very stiff couplings, no controller dynamics, identical cycles (with
# cycle-to-cycle variation a constant brake lets the speed wander), no pitch error, a 1 GHz
# timer: the speed is crankmon's rigid model with J_E = crank + flywheel + dynamometer,
# within the timer's quantisation (in the analysis band, 1.5e-5 rad/s at 1 GHz; the default
# drive line gives 0.02)
"$SIM" -n 4 --stiff --no-controller --pitch-error 0 --pressure-noise 0 --fuel-cov 0 \
    --soc-jitter 0 --clock 1e9 "$T/r" || exit 99
jr=$(sed -n 's/^# rigid_inertia_kgm2: //p' "$T/r/truth.csv")
# what a rigid model sees at the firing frequency: with 3 kHz couplings, the whole chain
jf=$(sed -n 's/^# JE_firing_kgm2: //p' "$T/r/truth.csv")
check "stiff: the firing-frequency J_E $jf is crank + flywheel + dynamometer $jr (0.5 %)" \
    near "$jf" "$jr" 0.005
# (and a rigid crank: the engine file's crank mode describes the real drive line, not --stiff)
sed -e "s/^inertia_kgm2 = .*/inertia_kgm2 = $jr/" -e '/^crank_mode_Hz/d' "$ENGINE" >"$T/rigid.ini"
sed -i 's/^# engine: .*/# engine: rigid/' "$T/r/speed.csv"
run_cm -b -e "$T/rigid.ini" -o "$T/r.csv" "$T/r"
for row in 2 3 4; do
    check "rigid limit, cycle $row: dw0_rms $(col "$T/r.csv" dw0_rms $row) < 5e-4 rad/s" \
        within "$(col "$T/r.csv" dw0_rms $row)" 0 0.0005
done
# and at the default 10 MHz, the residual is the in-band quantisation noise (0.0015 rad/s,
# see batch.sh)
"$SIM" -n 3 --stiff --no-controller --pitch-error 0 --pressure-noise 0 --fuel-cov 0 \
    --soc-jitter 0 "$T/r7" || exit 99
sed -i 's/^# engine: .*/# engine: rigid/' "$T/r7/speed.csv"
run_cm -b -e "$T/rigid.ini" -o "$T/r7.csv" "$T/r7"
check "rigid limit at 10 MHz: dw0_rms $(col "$T/r7.csv" dw0_rms 3) is quantisation (0.0008 to 0.003)" \
    within "$(col "$T/r7.csv" dw0_rms 3)" 0.0008 0.003
# the flexible drive line is what makes the plant richer than the model
run_cm -b -o "$T/flex.csv" "$T/h"
check "default drive line departs from the rigid model: dw0_rms $(col "$T/flex.csv" dw0_rms 3) > 0.01" \
    within "$(col "$T/flex.csv" dw0_rms 3)" 0.01 10

# a four-stroke engine
"$SIM" -n 2 -e inline6-4s --rpm 1500 --load 1500 "$T/four" || exit 99
check "four-stroke: 120 tooth intervals a cycle" test "$(grep -c '^1,' "$T/four/speed.csv")" -eq 120
check "four-stroke: 1440 pressure points a cycle" test "$(grep -c '^1,' "$T/four/pressure.csv")" -eq 1440
run_cm -b -e inline6-4s -o "$T/four.csv" "$T/four"
expect_status 0 "crankmon reads the four-stroke recording"
check "four-stroke rpm near 1500" within "$(col "$T/four.csv" rpm 2)" 1490 1510

# speed only
"$SIM" -n 2 --no-pressure "$T/sp" || exit 99
check "--no-pressure writes no pressure.csv" test ! -e "$T/sp/pressure.csv"

# the bundled recordings are what data/README's commands make
if [ -f "$srcdir/data/healthy/speed.csv" ]; then
    cmd=$(sed -n 's/^    crankmon-sim \(.*\) data\/healthy$/\1/p' "$srcdir/data/README")
    # shellcheck disable=SC2086
    "$SIM" $cmd "$T/healthy" || exit 99
    check "data/healthy is reproduced byte for byte by: crankmon-sim $cmd" \
        cmp -s "$T/healthy/speed.csv" "$srcdir/data/healthy/speed.csv"
fi

# usage errors
"$SIM" --fuel 1,1,1 "$T/x" 2>"$T/err"
check "--fuel with 3 factors for 6 cylinders: status 64" test $? -eq 64
"$SIM" --misfire 9Q "$T/x" 2>"$T/err"
check "--misfire of an unknown cylinder: status 64" test $? -eq 64
"$SIM" --rpm fast "$T/x" 2>"$T/err"
check "--rpm fast: status 64" test $? -eq 64
"$SIM" 2>"$T/err"
check "no directory: status 64" test $? -eq 64
"$SIM" -e nonesuch "$T/x" 2>"$T/err"
check "unknown engine: status 78" test $? -eq 78
summary
