#!/bin/sh
# pickup.sh — the pickup-signal source (--pickup) against crankmon-sim's true tooth edges:
# edge times, missing-tooth wheels, glitches, a cam channel, raw samples on standard input,
# the same answers as the counter timings of the same run, and bad input of every kind.
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:-$(dirname "$CRANKMON")/crankmon-sim}
EDGES=$(dirname "$CRANKMON")/../tests/pickup_edges
I6=$T/i6-60-2.ini
# the bundled inline six with a 60-2 wheel: teeth 58 and 59 missing, tooth 0 after the gap
sed 's/^teeth = 60$/teeth = 60\npattern = 60-2/' "$srcdir/share/engines/inline6-4s.ini" >"$I6"

# edge_stats TRUTH DETECTED: n, rms error [us], max error [us], detected edges without truth
edge_stats() {
    awk -F, 'FNR == NR { if ($1 ~ /^[0-9]+$/) t[$1 "," $2] = $3; next }
        { k = $1 "," $2; if (!(k in t)) { if ($4 == 0) miss++; next }
          if ($4 == 1) next
          d = ($3 - t[k]) * 1e6; n++; ss += d * d; if (d < 0) d = -d; if (d > mx) mx = d }
        END { printf "%d %.3f %.3f %d\n", n, n ? sqrt(ss / n) : -1, mx, miss }' "$1" "$2"
}
# counts FILE NAME: a count from pickup_edges' summary line
counts() { tr ' ' '\n' <"$1" | awk -v k="$2" 'prev == k { print; exit } { prev = $0 }'; }

# 1. edge times within 1 us rms of the truth at 1200 rpm, with noise and hum (defaults:
# noise 0.002, hum 0.003 of full scale, tooth amplitude 0.3): the 6V-92TA's 118 teeth with
# a reference channel, at 192 and 96 kHz
for r in 192000 96000; do
    "$SIM" -n 6 --no-pressure --pickup-rate $r --pickup-out "$T/e$r.wav" "$T/e$r" || exit 99
    "$EDGES" "$ENGINE" "$T/e$r.wav" >"$T/e$r.det" 2>"$T/e$r.err"
    check "pickup_edges on the $r Hz signal: $(cat "$T/e$r.err")" test $? -eq 0
    set -- $(edge_stats "$T/e$r/edges.csv" "$T/e$r.det")
    check "$r Hz: every edge of 6 cycles found ($1 of 708)" test "$1" -eq 708
    check "$r Hz: edge times $2 us rms of the truth (under 1)" below "$2" 1.0
    check "$r Hz: worst edge $3 us (under 3)" below "$3" 3.0
    check "$r Hz: no edge without a truth ($4)" test "$4" -eq 0
done

# 2. a 60-2 wheel on the four-stroke inline six, clean signals, 600 to 4000 rpm: no sync
# lost, every cycle and every edge; the filled teeth flagged (57, 58, 59 of each turn)
for rpm in 600 1200 4000; do
    "$SIM" -e "$I6" --rpm $rpm -n 4 --no-pressure --pickup-noise 0 --pickup-hum 0 \
        --pickup-out "$T/w$rpm.wav" "$T/w$rpm" || exit 99
    "$EDGES" "$I6" "$T/w$rpm.wav" >"$T/w$rpm.det" 2>"$T/w$rpm.err"
    set -- $(edge_stats "$T/w$rpm/edges.csv" "$T/w$rpm.det")
    check "60-2 at $rpm rpm: 4 cycles ($(counts "$T/w$rpm.err" cycles))" \
        test "$(counts "$T/w$rpm.err" cycles)" -eq 4
    check "60-2 at $rpm rpm: sync never lost" test "$(counts "$T/w$rpm.err" sync_lost)" -eq 0
    check "60-2 at $rpm rpm: all 456 real edges ($1)" test "$1" -eq 456
    check "60-2 at $rpm rpm: edges $2 us rms (under 1)" below "$2" 1.0
    check "60-2 at $rpm rpm: 6 filled intervals a cycle" \
        test "$(awk -F, '$4 == 1' "$T/w$rpm.det" | wc -l)" -eq 24
done
check "the four-stroke's phase choice is stated" grep -q "without a cam channel" "$T/w1200.err"
# the filled teeth's interpolated times: within 5 us of where the teeth would be
awk -F, '$1 == 1 && ($2 == 57 || $2 == 60) { t[$2] = $3 } END { print t[60] - t[57] }' \
    "$T/w1200.det" >"$T/span"
check "the gap spans 3 pitches at 1200 rpm (2.5 ms)" within "$(cat "$T/span")" 0.00245 0.00255

# 3. a glitch every 1000 teeth (in turn a narrow spike pair, a lost tooth, a doubled tooth):
# each caught: the spikes rejected (two pulses); the lost tooth filled in, marked and
# counted, its cycle kept (the next edge is where the one after it is due); the doubled
# tooth loses sync, the wheel re-synced at the next gap with one cycle lost; every edge
# handed out right
"$SIM" -e "$I6" -n 30 --no-pressure --pickup-glitch 1000 --pickup-out "$T/g.wav" "$T/g" || exit 99
ng=$(sed -n 's/^# glitches: //p' "$T/g/edges.csv")
"$EDGES" "$I6" "$T/g.wav" >"$T/g.det" 2>"$T/g.err"
set -- $(edge_stats "$T/g/edges.csv" "$T/g.det")
check "3 glitches injected ($ng)" test "$ng" -eq 3
check "the spike pair rejected ($(counts "$T/g.err" glitches) pulses)" \
    test "$(counts "$T/g.err" glitches)" -eq 2
check "the lost tooth filled in ($(counts "$T/g.err" lost_filled))" \
    test "$(counts "$T/g.err" lost_filled)" -eq 1
check "the doubled tooth caught ($(counts "$T/g.err" sync_lost))" \
    test "$(counts "$T/g.err" sync_lost)" -eq 1
check "one cycle lost: 29 of 30 ($(counts "$T/g.err" cycles))" \
    test "$(counts "$T/g.err" cycles)" -eq 29
# the lost tooth's two intervals marked in its own cycle, beside the wheel's 6 a cycle
check "filled intervals: 6 a cycle and the lost tooth's 2 ($(awk -F, '$4 == 1' "$T/g.det" | wc -l))" \
    test "$(awk -F, '$4 == 1' "$T/g.det" | wc -l)" -eq $((29 * 6 + 2))
check "every edge handed out where the truth has it: $1 of $((29 * 114 - 2)), $4 stray" \
    sh -c "test '$4' -eq 0 && test '$1' -eq $((29 * 114 - 2))"
check "every edge handed out within $3 us of the truth (under 3)" below "$3" 3
# the lost tooth's own edge, interpolated: within 5 us of the truth
lost=$(awk -F, 'FNR == NR { if ($1 ~ /^[0-9]+$/) t[$1 "," $2] = $3; next }
    $4 == 1 && prev4 == 1 && $2 != 58 && $2 != 59 && $2 != 118 && $2 != 119 {
        d = ($3 - t[$1 "," $2]) * 1e6; print (d < 0 ? -d : d); exit }
    { prev4 = $4 }' "$T/g/edges.csv" "$T/g.det")
check "the lost tooth's filled-in edge within 5 us of the truth (${lost:-none} us)" below "${lost:-99}" 5
check "the lost tooth reported with its sample" \
    grep -q "sample [0-9]* (.* s): a tooth edge missing (a lost tooth) after tooth [0-9]* of cycle [0-9]*: filled in" "$T/g.err"
check "the doubled tooth reported" grep -q "an extra tooth edge" "$T/g.err"

# 4. a cam channel gives the four-stroke's phase: the cycles as the truth numbers them
"$SIM" -e "$I6" -n 3 --no-pressure --pickup-cam --pickup-out "$T/cam.wav" "$T/cam" || exit 99
"$EDGES" "$I6" "$T/cam.wav" 0 2 >"$T/cam.det" 2>"$T/cam.err"
set -- $(edge_stats "$T/cam/edges.csv" "$T/cam.det")
check "cam channel: 3 cycles, every edge where the truth has it ($1 of 342, $4 stray)" \
    sh -c "test '$1' -eq 342 && test '$4' -eq 0"
check "cam channel stated" grep -q "from the cam on channel 2" "$T/cam.err"

# 5. J_E and the cylinder decision from the pickup as from the counter timings of the same
# run: the 6V-92TA at 1200 rpm, cylinder 3 (firing order) at half fuel, 96 kHz
"$SIM" -n 16 --fuel 1,1,0.5,1,1,1 --pickup-rate 96000 --pickup-out "$T/m.wav" "$T/m" || exit 99
run_cm -b -o "$T/m1.csv" "$T/m"
expect_status 0 "counter timings"
run_cm -b --pickup "$T/m.wav" -o "$T/m2.csv" "$T/m"
expect_status 0 "pickup with the recording's pressures"
expect_rows "$T/m2.csv" 16 "pickup: a row a cycle"
jstat() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    { s += $h["JE_kgm2"]; n++; if ($h["fault"] == 3) f++ } END { printf "%.4f %d\n", s / n, f }' "$1"; }
set -- $(jstat "$T/m1.csv") $(jstat "$T/m2.csv")
echo "J_E counter $1 kg m^2 (cylinder 3 found in $2 of 16), pickup $3 kg m^2 ($4 of 16)"
check "pickup J_E $3 within 2 % of the counter's $1" near "$3" "$1" 0.02
check "cylinder 3 found in every window from both ($2, $4)" sh -c "test $2 -eq 16 && test $4 -eq 16"

# 6. raw samples on standard input (arecord -f S32_LE -r 96000 -c 2 | crankmon --pickup -)
"$SIM" -n 3 --no-pressure --pickup-rate 96000 --pickup-out "$T/raw.raw" "$T/raw" || exit 99
"$CRANKMON" -b --pickup - --pickup-rate 96000 --pickup-format S32_LE --pickup-channels 2 \
    -o "$T/raw.csv" <"$T/raw.raw" 2>"$T/err"
st=$?
expect_status 0 "raw S32_LE on standard input"
expect_rows "$T/raw.csv" 3 "raw S32_LE on standard input"

# 7. bad input: a clear one-line error, or a counted skip; never a wrong tooth count
head -c 384000 /dev/zero >"$T/zero.raw"
run_cm -b -e "$I6" --pickup - --pickup-rate 96000 --pickup-format S16_LE <"$T/zero.raw"
expect_status 65 "silence"
expect_err "no tooth edges found" "silence"
run_cm -b --pickup "$T/e96000.wav" --pickup-rate 192000
expect_status 65 "a rate that is not the file's"
expect_err "the file's sample rate is 96000 Hz, --pickup-rate says 192000 Hz" "wrong rate"
run_cm -b --pickup - --pickup-rate 10 --pickup-format S32_LE --pickup-channels 2 <"$T/raw.raw"
expect_status 65 "raw samples at a wrong rate"
expect_err "is the sample rate right?" "raw samples at a wrong rate"
run_cm -b --pickup "$T/e96000.wav" --pickup-ref 0
expect_status 65 "an even wheel without its reference"
expect_err "needs a once-per-revolution reference" "an even wheel without its reference"
run_cm -b -e "$I6" --pickup "$T/w1200.wav" --pickup-cam 2
expect_status 65 "a channel missing"
expect_err "channel 2 (--pickup-cam) is missing: the signal has 1 channel" "a channel missing"
sed 's/^teeth = 118$/teeth = 118\npattern = 118-2/' "$ENGINE" >"$T/gap.ini"
run_cm -b -e "$T/gap.ini" --pickup "$T/e96000.wav"
expect_status 65 "a gap that never comes"
expect_err "no gap of the 118-2 wheel in 354 tooth edges" "a gap that never comes"
check "a gap that never comes: one message, not one per edge" test "$(wc -l <"$T/err")" -le 2
run_cm -b --pickup "$T/nothing.wav"
expect_status 66 "no such file"
run_cm -b --pickup "$ENGINE"
expect_status 65 "not a sound file"
expect_err "not a sound file libsndfile reads" "not a sound file"
"$SIM" -n 3 --no-pressure --pickup-amp 2.5 --pickup-out "$T/clip.wav" "$T/clip" || exit 99
"$EDGES" "$ENGINE" "$T/clip.wav" >"$T/clip.det" 2>"$T/clip.err"
set -- $(edge_stats "$T/clip/edges.csv" "$T/clip.det")
check "clipped: said so" grep -q "clipped" "$T/clip.err"
check "clipped: every edge ($1 of 354)" test "$1" -eq 354
check "clipped: every edge within $3 us (under 3)" below "$3" 3
sed 's/^teeth = 118$/teeth = 118\npattern = 60-2/' "$ENGINE" >"$T/bad.ini"
run_cm -b -e "$T/bad.ini" -c quit
expect_status 78 "pattern against teeth"
expect_err "pattern: 60 teeth, but teeth = 118" "pattern against teeth"

summary
