#!/bin/sh
# commission.sh — the commissioning state: without a baseline no cylinder is called healthy
# (batch, store and console), and a cylinder far beyond the engine file's limits is still
# flagged; the status line says what is loaded, or UNCOMMISSIONED.
. "$srcdir/tests/lib.sh"
SIM=${CRANKMON_SIM:?}
D=$srcdir/data
[ -f "$D/underfuel-3L/speed.csv" ] || { echo "no bundled data: skipped"; exit 77; }
# column NAME of every row, space separated
colv() { awk -F, -v name="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i }
    NR > 1 { printf "%s ", $c }' "$1"; }

# --- no baseline: not judged, never healthy ------------------------------------------------
run_cm -b -c "average 10" -o "$T/u3L.csv" "$D/underfuel-3L"
expect_status 0 "underfuel-3L without a baseline"
check "no baseline: the fault column is empty, never 0 ($(colv "$T/u3L.csv" fault))" \
    test "$(colv "$T/u3L.csv" fault)" = "   "
check "no baseline: every window unjudged ($(colv "$T/u3L.csv" judgement))" \
    test "$(colv "$T/u3L.csv" judgement)" = "unjudged unjudged unjudged "
check "no calibration: every window marked uncalibrated ($(colv "$T/u3L.csv" calibrated))" \
    test "$(colv "$T/u3L.csv" calibrated)" = "0 0 0 "
check "the new columns follow fault_label" \
    sh -c "head -1 '$T/u3L.csv' | grep -q ',fault,fault_label,judgement,calibrated$'"
run_cm -b -c "average 10" --format json "$D/underfuel-3L"
check "JSON: fault null, judgement \"unjudged\", calibrated 0" \
    test "$(grep -c '"fault":null,"fault_label":null,"judgement":"unjudged","calibrated":0}$' "$T/out")" -eq 3
# the healthy engine, without a baseline: not judged either, and no false alarm from the
# engine file's limits
run_cm -b -c "average 10" -o "$T/h.csv" "$D/healthy"
check "healthy, no baseline: unjudged, no fault ($(colv "$T/h.csv" fault))" \
    test "$(colv "$T/h.csv" fault)$(colv "$T/h.csv" judgement)" = "   unjudged unjudged unjudged "
# a misfire is beyond the engine file's limits (mu - k s = 0.865 of the window's median):
# flagged without a baseline (the decision written in crankmon(1))
"$SIM" -n 30 -s 7301 --misfire 3L "$T/mis" >/dev/null || exit 99
run_cm -b -c "average 10" -o "$T/mis.csv" "$T/mis"
check "misfire 3L, no baseline: flagged in every window ($(colv "$T/mis.csv" fault))" \
    test "$(colv "$T/mis.csv" fault)$(colv "$T/mis.csv" judgement)" = "3 3 3 fault fault fault "
# a baseline set by hand is the technician's: judged against it
run_cm -b -c "average 10" -c "baseline set 1.04 0.07" -o "$T/set.csv" "$D/healthy"
check "baseline set: judged, healthy ($(colv "$T/set.csv" judgement))" \
    test "$(colv "$T/set.csv" fault)$(colv "$T/set.csv" judgement)" = "0 0 0 healthy healthy healthy "
# while a baseline is learned the windows say so
run_cm -b -c "average 10" -c "baseline learn 2" -o "$T/l.csv" "$D/healthy"
check "learning, then judged ($(colv "$T/l.csv" judgement))" \
    test "$(colv "$T/l.csv" judgement)" = "learning healthy healthy "
# the report says it too
run_cm -b -c "average 10" -c report "$D/underfuel-3L"
check "report: no window called healthy, 3 not judged" \
    grep -q 'decision: healthy in 0 windows, not judged in 3 (no baseline learned with this model)' "$T/out"
check "report: uncalibrated said" grep -q 'UNCALIBRATED (no calibrate save)' "$T/out"

# the store holds what the results file holds
if command -v sqlite3 >/dev/null 2>&1; then
    run_cm -b --store "$T/s.db" -c "average 10" -o /dev/null "$D/underfuel-3L"
    expect_status 0 "stored"
    check "store: fault NULL, judgement unjudged, calibrated 0, model thesis" \
        test "$(sqlite3 "$T/s.db" "SELECT COUNT(*) FROM windows WHERE fault IS NULL AND
            judgement = 'unjudged' AND calibrated = 0 AND model = 'thesis'")" = 3
fi

# --- the console, without a baseline: not judged, UNCOMMISSIONED, UNCALIBRATED -----------
if command -v tmux >/dev/null 2>&1; then
    mkdir -p "$T/state"
    . "$srcdir/tests/tmux.sh"
    $TM new-session -d -s cm -x 80 -y 24 \
        "env LC_ALL=C TERM=xterm XDG_STATE_HOME='$T/state' \
         '$CRANKMON' --no-store --rate 0 -c 'average 10' '$D/underfuel-3L'; sleep 60"
    check "console: the recording ends" wait_for " ENDED cycle 29 "
    check "console: not judged (no baseline)" wait_for "not judged (no baseline)"
    check "console: UNCOMMISSIONED in the status line" status_has " rpm | UNCOMMISSIONED | "
    check "console: the bars say UNCALIBRATED" wait_for "dP per cylinder UNCALIBRATED"
    check "console: nothing says healthy" sh -c "! $TM capture-pane -p -t cm | grep -q healthy"
    check "console: no bar drawn as healthy ('=')" \
        sh -c "! $TM capture-pane -p -t cm | grep -E ' [1-6] (1L|3R|3L|2R|2L|1R) ' | grep -q '='"
    $TM send-keys -t cm "quit" Enter
fi

summary
