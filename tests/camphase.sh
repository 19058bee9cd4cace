#!/bin/sh
# camphase.sh — a four-stroke pickup without a cam channel, its recording begun in either
# revolution of a cycle: the cam phase chosen from the combustion pattern where the speed
# can tell, and the ambiguity said, with the cylinders it swaps, where it cannot.
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:-$(dirname "$CRANKMON")/crankmon-sim}
# the bundled inline six (firing 1-5-3-6-2-4 every 120 degrees) with a 60-2 wheel; and an
# inline five (every 144 degrees), which a 360-degree shift does not map onto itself
I6=$T/i6.ini I5=$T/i5.ini
sed 's/^teeth = 60$/teeth = 60\npattern = 60-2/' "$srcdir/share/engines/inline6-4s.ini" >"$I6"
sed -e 's/^cylinders = 6/cylinders = 5/' -e 's/^phase_deg = .*/phase_deg = 0, 144, 288, 432, 576/' \
    -e 's/^labels = .*/labels = 1, 2, 4, 5, 3/' "$I6" >"$I5"
# weakest FILE: per row, the cylinder (firing index) of the lowest IMEP; rows' weakest, one a line
weakest() {
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
        { m = 1e9; for (c = 1; h["imep" c "_MPa"]; c++) { v = $h["imep" c "_MPa"]; if (v < m) { m = v; a = c } }
          print a }' "$1" | sort | uniq -c | awk '{ printf "%s:%s ", $2, $1 }'
}
# mean FILE COLUMN
mean() { awk -F, -v c="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; next }
    { s += $k; n++ } END { if (n) printf "%.6g\n", s / n }' "$1"; }

# the inline six, cylinder 3 of the firing order (label 3) at 80 % fuel, 12 cycles at
# 1200 rpm, 96 kHz; the signal begun in the first revolution of a cycle, and in the second
for s in 0 1; do
    "$SIM" -e "$I6" -n 12 --fuel 1,1,0.8,1,1,1 --pickup-rate 96000 --pickup-start $s \
        --pickup-out "$T/s$s.wav" "$T/s$s" >/dev/null || exit 99
done

# 1. from speed alone the two phases are the same engine with cylinders renamed: said, with
# the pairs; the weak cylinder shows as 3 or as its partner 6 (label 4), as the start falls
for s in 0 1; do
    run_cm -b -e "$I6" --pickup "$T/s$s.wav" -o "$T/o$s.csv"
    expect_status 0 "speed only, start in revolution $((s + 1))"
    expect_err "cam phase undecidable from the speed: a 360-degree shift maps this engine's firing order onto itself, and there are no pressures; analysed as read, cylinders 1/6, 5/2, 3/4 may be swapped" \
        "speed only, start in revolution $((s + 1))"
done
check "speed only, first revolution: the weak cylinder is 3 in all 12 ($(weakest "$T/o0.csv"))" \
    test "$(weakest "$T/o0.csv")" = "3:12 "
check "speed only, second revolution: it is 6, label 4, the partner said ($(weakest "$T/o1.csv"))" \
    test "$(weakest "$T/o1.csv")" = "6:12 "

# 2. with the measured pressures the cylinders' differences decide: as read from the first
# revolution; a revolution later from the second, each cycle then the second turn of one
# read and the first of the next, with the next's number and pressures
for s in 0 1; do
    run_cm -b -e "$I6" --pickup "$T/s$s.wav" -o "$T/p$s.csv" "$T/s$s"
    expect_status 0 "with pressures, start in revolution $((s + 1))"
    cp "$T/err" "$T/err$s"
done
check "with pressures, first revolution: as read" \
    grep -q "cam phase from the combustion pattern: the cycles as read (correlation +\(0\.[5-9]\|1\.00\)" "$T/err0"
check "with pressures, second revolution: 360 degrees later" \
    grep -q "cam phase from the combustion pattern: each cycle begins 360 degrees after the tooth 0 first found (correlation -\(0\.[5-9]\|1\.00\)" "$T/err1"
expect_rows "$T/p0.csv" 12 "with pressures, first revolution: every cycle"
expect_rows "$T/p1.csv" 11 "with pressures, second revolution: the cycles begun in it"
check "with pressures, second revolution: cycles 1 to 11" \
    test "$(col "$T/p1.csv" cycle 1)-$(col "$T/p1.csv" cycle 11)" = "1-11"
check "with pressures: the weak cylinder is 3 in every window ($(weakest "$T/p0.csv"); $(weakest "$T/p1.csv"))" \
    test "$(weakest "$T/p0.csv")$(weakest "$T/p1.csv")" = "3:12 3:11 "
j0=$(mean "$T/p0.csv" JE_kgm2) j1=$(mean "$T/p1.csv" JE_kgm2)
check "with pressures: J_E $j1 kg m^2 from the second revolution, $j0 from the first (within 0.5 %)" \
    near "$j1" "$j0" 0.005
i0=$(mean "$T/p0.csv" imep3_MPa) i1=$(mean "$T/p1.csv" imep3_MPa)
check "with pressures: cylinder 3's IMEP $i1 MPa from the second, $i0 from the first (within 2 %)" \
    near "$i1" "$i0" 0.02

# 3. the inline five: the shift moves each firing onto a gas-exchange TDC, and speed alone
# decides, from the template with every cylinder alike
for s in 0 1; do
    "$SIM" -e "$I5" -n 8 --load 800 --no-pressure --pickup-rate 96000 --pickup-start $s \
        --pickup-out "$T/f$s.wav" "$T/f$s" >/dev/null || exit 99
    run_cm -b -e "$I5" --pickup "$T/f$s.wav" -o "$T/f$s.csv"
    expect_status 0 "inline five, start in revolution $((s + 1))"
    cp "$T/err" "$T/ferr$s"
done
check "inline five, first revolution: as read, from speed alone" \
    grep -q "the cycles as read (correlation +\(0\.[5-9]\|1\.00\).*from the template, cylinders alike)" "$T/ferr0"
check "inline five, second revolution: 360 degrees later, from speed alone" \
    grep -q "each cycle begins 360 degrees after the tooth 0 first found (correlation -\(0\.[5-9]\|1\.00\).*from the template" "$T/ferr1"
r0=$(mean "$T/f0.csv" imep1_MPa) r1=$(mean "$T/f1.csv" imep1_MPa)
check "inline five: cylinder 1's IMEP $r1 MPa from the second revolution, $r0 from the first (within 2 %)" \
    near "$r1" "$r0" 0.02
summary
