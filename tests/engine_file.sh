#!/bin/sh
# engine_file.sh — --engine by name and by path; a bad engine file stops with status 78.
. "$srcdir/tests/lib.sh"
"$MKREC" "$T/rec" "$ENGINE" 2 ticks 1e9 >/dev/null || exit 99

run_cm -b -e ddc-6v92ta "$T/rec"
expect_status 0 "engine by name"
run_cm -b -e "$ENGINE" "$T/rec"
expect_status 0 "engine by path"
run_cm -b -e no-such-engine "$T/rec"
expect_status 78 "unknown engine name"
expect_err "no-such-engine.ini: cannot open engine file" "unknown engine message"

sed 's/^teeth = 118/teeth = many/' "$ENGINE" >"$T/bad.ini"
line=$(grep -n '^teeth' "$T/bad.ini" | cut -d: -f1)
run_cm -b -e "$T/bad.ini" "$T/rec"
expect_status 78 "bad key"
expect_err "$T/bad.ini:$line: teeth: not a number" "bad key message"

sed '/^piston_area_m2/d' "$ENGINE" >"$T/miss.ini"
run_cm -b -e "$T/miss.ini" "$T/rec"
expect_status 78 "missing key"
expect_err "piston_area_m2: missing from [engine]" "missing key message"

# the recording names its engine; another engine file is warned about, not refused
sed 's/^inertia_kgm2 = .*/inertia_kgm2 = 4.2/' "$ENGINE" >"$T/other.ini"
run_cm -b -e "$T/other.ini" "$T/rec"
expect_status 0 "other engine file"
expect_err "recorded on engine 'ddc-6v92ta', analysed as 'other'" "engine mismatch warning"
summary
