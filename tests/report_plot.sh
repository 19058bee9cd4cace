#!/bin/sh
# report_plot.sh — report FILE.pdf|png|svg: the commissioning report's pictures. One page or
# image per topic (6), decoded and looked into: a PNG of A4 at 150 dpi with real drawing on
# it, a PDF of six A4 pages whose text holds the axes' units and the thesis's tables, six
# well-formed SVG files; the fault bar drawn red on a faulty recording and on no healthy one;
# nothing from PLplot on the terminal; bad file names refused on one line. A build without
# PLplot says so on one line (exit 65) and keeps plain report; the rest is then skipped.
. "$srcdir/tests/lib.sh"
H=$srcdir/data/healthy

if [ "${CM_PLOT:-no}" != yes ]; then
    run_cm -b -c "report $T/r.png" "$H"
    expect_status 65 "no PLplot: report FILE fails as a command does"
    expect_err "report: this build has no plotting (configure found no PLplot)" "no PLplot"
    check "no PLplot: one line" test "$(wc -l <"$T/err")" -eq 1
    check "no PLplot: no file" test ! -e "$T/r.png"
    run_cm -b -c report "$H"
    expect_status 0 "no PLplot: plain report"
    check "no PLplot: plain report prints Table 5.1" grep -q "^Table 5.1" "$T/out"
    summary || exit 1
    echo "report_plot.sh: this build has no PLplot (configure --without-plplot or none found): the pictures are not tested"
    exit 77
fi
command -v pdfinfo >/dev/null && command -v pdftoppm >/dev/null && command -v pdftotext >/dev/null ||
    { echo "report_plot.sh: needs pdfinfo, pdftoppm and pdftotext (Debian poppler-utils)"; exit 99; }
command -v xmllint >/dev/null || { echo "report_plot.sh: needs xmllint (Debian libxml2-utils)"; exit 99; }
[ -x "${PNGSTAT:-}" ] || { echo "report_plot.sh: no tests/pngstat (configure found no libpng)"; exit 99; }

# pngok WHAT FILE: A4 landscape at 150 dpi, more than 20 kB, many colours, 1-60 % ink
pngok() {
    s=$("$PNGSTAT" "$2") || { bad "$1: $2 not a PNG"; return; }
    set -- "$1" "$2" $s
    if [ "$3" -eq 1754 ] && [ "$4" -eq 1240 ]; then ok; else bad "$1: $3x$4, want 1754x1240"; fi
    if [ "$(wc -c <"$2")" -gt 20000 ]; then ok; else bad "$1: $(wc -c <"$2") bytes"; fi
    if [ "$5" -gt 20 ]; then ok; else bad "$1: $5 colours"; fi
    if within "$6" 0.01 0.60; then ok; else bad "$1: ink $6 of the page"; fi
}

# --- PNG: r.png, r-2.png ... r-6.png -----------------------------------------------------
run_cm -b -c "report $T/r.png" "$H"
expect_status 0 "report r.png"
check "report r.png says what it wrote" \
    grep -qxF "report: 6 images written, $T/r.png to $T/r-6.png" "$T/out"
check "report r.png: nothing else on standard output (the tables are in the pictures)" \
    test "$(wc -l <"$T/out")" -eq 1
check "report r.png: nothing on standard error (PLplot's chatter caught)" test ! -s "$T/err"
pngok "healthy r.png (delta omega)" "$T/r.png"
for k in 2 3 4 5 6; do pngok "healthy r-$k.png" "$T/r-$k.png"; done
check "six images, no seventh" test ! -e "$T/r-7.png"
check "no temporary file left" test -z "$(ls "$T" | grep -v '^r\(-[2-6]\)\{0,1\}\.png$' | grep -v '^xdg-data$' | grep -v '^out$' | grep -v '^err$')"
# the bars (image 4) without a baseline: not judged, drawn grey, neither green nor red
# (the palette of console/plot.c: green 30,140,30; red 200,30,30; grey 110,110,110)
set -- $("$PNGSTAT" "$T/r-4.png" 110 110 110)
check "no baseline: the bars grey, not judged (5-60 % of the image: $5)" within "$5" 0.05 0.60
set -- $("$PNGSTAT" "$T/r-4.png" 30 140 30)
check "no baseline: no bar drawn healthy ($5)" within "$5" 0 0
set -- $("$PNGSTAT" "$T/r-4.png" 200 30 30)
check "no baseline: no bar drawn faulty ($5)" within "$5" 0 0

# --- a faulty recording after commissioning: 3L drawn red, the others green ------------------
D=$srcdir/data
run_cm -b -c "average 10" -c "calibrate save $T/cal.ini" -c "baseline learn 3" \
    -c "baseline save $T/base.ini" -o /dev/null "$H"
expect_status 0 "commissioning on data/healthy"
run_cm -b -c "average 10" --calibration "$T/cal.ini" --baseline "$T/base.ini" \
    -c "report $T/f.png" "$D/underfuel-3L"
expect_status 0 "report f.png on underfuel-3L"
set -- $("$PNGSTAT" "$T/f-4.png" 200 30 30)
# one bar of six, 0.6 of the slot wide, from the axis to 0.90 of a range about 0.87-1.07
check "underfuel-3L bars: one bar drawn faulty (red, 0.3-6 % of the image: $5)" \
    within "$5" 0.003 0.06
set -- $("$PNGSTAT" "$T/f-4.png" 30 140 30)
check "underfuel-3L bars: the other five healthy (green, 5-60 %: $5)" within "$5" 0.05 0.60
set -- $("$PNGSTAT" "$T/f-4.png" 110 110 110)
check "underfuel-3L bars: none left not judged ($5)" within "$5" 0 0.002
for k in "" -2 -3 -4 -5 -6; do pngok "underfuel-3L f$k.png" "$T/f$k.png"; done

# --- PDF: six pages ------------------------------------------------------------------------
run_cm -b -c "report $T/r.pdf" "$H"
expect_status 0 "report r.pdf"
check "report r.pdf says so" grep -qxF "report: 6 pages written to $T/r.pdf" "$T/out"
check "report r.pdf: nothing on standard error" test ! -s "$T/err"
pdfinfo "$T/r.pdf" >"$T/info" 2>&1
check "PDF: six pages, one per topic" grep -qE '^Pages: +6$' "$T/info"
check "PDF: A4 landscape (842 x 595 pts)" grep -qE '^Page size: +842 x 595 pts' "$T/info"
check "PDF: no second file" test ! -e "$T/r-2.pdf"
pdftoppm -r 60 -f 1 -l 1 -png "$T/r.pdf" "$T/page" || bad "pdftoppm"
p1=$(ls "$T"/page*.png | head -n 1)
set -- $("$PNGSTAT" "$p1")
check "PDF page 1 rendered: not one colour ($3 colours)" test "$3" -gt 20
check "PDF page 1 rendered: ink 1-60 % ($4)" within "$4" 0.01 0.60
pdftotext "$T/r.pdf" "$T/r.txt"
check "PDF: the delta omega axis in rad/s against crank angle in deg" \
    sh -c "grep -q 'rad/s' '$T/r.txt' && grep -q 'crank angle after cylinder 1 TDC \[deg\]' '$T/r.txt'"
check "PDF: the gas torque in N m" grep -q 'gas torque \[N m\]' "$T/r.txt"
check "PDF: the pressures in MPa" grep -q 'pressure \[MPa\]' "$T/r.txt"
check "PDF: the titles say the recording and the engine" \
    grep -q "data/healthy - engine ddc-6v92ta (Detroit Diesel 6V-92TA)" "$T/r.txt"
check "PDF: the TDC marks labelled" grep -q '3L TDC' "$T/r.txt"
check "PDF: J_E in kg m^2 over cycles" grep -q 'cycle (the last of each window)' "$T/r.txt"
# (pdftotext makes runs of spaces one: so are the lines compared)
pdftotext -f 6 -l 6 -layout "$T/r.pdf" - | tr -s ' ' >"$T/p6.txt"
run_cm -b -c report "$H"
check "PDF page 6: Table 4.1" grep -q 'Table 4.1 Engine inertia J_E' "$T/p6.txt"
check "PDF page 6: Table 5.1" grep -q 'Table 5.1 Pressure variation dP' "$T/p6.txt"
# the same figures as plain report prints: 5.1's row of 3L
row=$(grep '^  3 3L' "$T/out" | tr -s ' ')
check "PDF page 6: 5.1's 3L row as plain report prints it ($row)" \
    grep -qF -- "$row" "$T/p6.txt"

# --- SVG: six well-formed files -------------------------------------------------------------
run_cm -b -c "report $T/s.svg" "$H"
expect_status 0 "report s.svg"
n=0
for f in "$T/s.svg" "$T"/s-[2-6].svg; do
    [ -f "$f" ] || continue
    n=$((n + 1))
    check "$(basename "$f") is well-formed XML" xmllint --noout "$f"
    check "$(basename "$f") is an SVG" grep -q '<svg' "$f"
done
check "six SVG files ($n)" test "$n" -eq 6

# --- bad file names: one line, nothing written --------------------------------------------
run_cm -b -c "report $T/r.txt" "$H"
expect_status 65 "report r.txt"
expect_err "report: '$T/r.txt': the pictures go to a .pdf, .png or .svg file" "report r.txt"
check "report r.txt: one line" test "$(wc -l <"$T/err")" -eq 1
run_cm -b -c "report $T/no/such/dir/r.png" "$H"
expect_status 65 "report into a directory that is not there"
expect_err "$T/no/such/dir/r.png: cannot write" "unwritable report file"
check "unwritable: one line" test "$(wc -l <"$T/err")" -eq 1
run_cm -b -c "report a.png b.png" "$H"
expect_status 65 "report with two files"
expect_err "usage: report [FILE.pdf|FILE.png|FILE.svg]" "report usage"

# --- at the console: a job, the pictures at its end, the screen left clean ---------------------
if command -v tmux >/dev/null 2>&1; then
    mkdir -p "$T/state"
    . "$srcdir/tests/tmux.sh"
    $TM new-session -d -s cm -x 80 -y 24 \
        "env LC_ALL=C TERM=xterm XDG_STATE_HOME='$T/state' '$CRANKMON' --rate 0.5 '$H' \
         2>'$T/console.err'; echo crankmon-exited-\$?; sleep 60"
    check "console: the prompt" wait_for "crankmon>"
    $TM send-keys -t cm "report $T/c.pdf" Enter
    check "console: report c.pdf answers when its job ends" wait_for "report: 6 pages written"
    check "console: six pages" sh -c "pdfinfo '$T/c.pdf' | grep -qE '^Pages: +6$'"
    check "console: nothing from PLplot on the screen" sh -c "! $TM capture-pane -p -t cm | grep -qi plplot"
    check "console: the status line still on the first row" retry status_has -E '(PLAYING|ENDED|PAUSED)'
    $TM send-keys -t cm "report $T/none/c.png" Enter
    check "console: an unwritable file on the message line" wait_for "$T/none/c.png: cannot write"
    $TM send-keys -t cm "quit" Enter
    check "console: quits" wait_for "crankmon-exited-0"
    check "console: nothing on standard error" test ! -s "$T/console.err"
else
    echo "report_plot.sh: tmux missing: the console's report not tried"
fi

summary
