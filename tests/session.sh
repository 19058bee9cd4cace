#!/bin/sh
# session.sh — the console means what the batch mode means: one baseline that other
# commands leave alone, long commands as jobs that leave the screen drawing, export at the
# prompt, one key path (resize, Tab-Tab, Ctrl-L), the terminal given back on SIGHUP, a
# terminal without cursor addressing refused.
. "$srcdir/tests/lib.sh"
command -v tmux >/dev/null 2>&1 || { echo "tmux missing: skipped"; exit 77; }
mkdir -p "$T/dd" "$T/state"
ln -s "$srcdir/share/engines" "$T/dd/engines"
. "$srcdir/tests/tmux.sh"
ENV="env LC_ALL=C TERM=xterm CRANKMON_DATADIR='$T/dd' XDG_STATE_HOME='$T/state'"
# start CMD: a new console session 'cm' running CMD (the old one goes after it started: a
# tmux server without sessions exits)
start() {
    $TM has-session -t cm 2>/dev/null && $TM rename-session -t cm cm-old
    $TM new-session -d -s cm -x 100 -y 30 "$1"
    $TM kill-session -t cm-old 2>/dev/null
    :
}
# a recording long enough (400 cycles, 20 s at real time) not to end while it is checked
"$MKREC" "$T/long" "$ENGINE" 400 ticks 1e7 >/dev/null || exit 99

# (after an answer long enough to page, a key goes back to the history and does only that:
# "q" C-u leaves the line empty either way)
# --- baseline learn survives other commands; the save waits for the learning ----------
start "$ENV '$CRANKMON' '$T/long'; echo crankmon-exited-\$?; sleep 60"
check "the console starts" wait_for " PLAYING cycle "
$TM send-keys -t cm "pause" Enter
check "paused" wait_for " PAUSED cycle "
$TM send-keys -t cm "baseline learn 3" Enter
check "learning" wait_for "learning from the next 3 windows"
$TM send-keys -t cm "show params" Enter
check "show params answers" wait_for "estimator  lsef"
$TM send-keys -t cm "q" C-u "lambda 0.99" Enter
check "lambda 0.99" wait_for "lambda=0.99 "
$TM send-keys -t cm "help" Enter
check "help answers" wait_for "estimator sls | ge"
$TM send-keys -t cm "q" C-u "baseline save $T/b.ini" Enter
check "baseline save says it waits for the learning" wait_for "saved to $T/b.ini once learned"
check "and writes nothing yet" test ! -e "$T/b.ini"
$TM send-keys -t cm "resume" Enter
check "the baseline is saved once learned" retry test -s "$T/b.ini"
check "from 3 windows ($(grep windows "$T/b.ini" 2>/dev/null))" grep -qx "windows = 3" "$T/b.ini"
check "at the recording's 1200 rpm +- 1" \
    within "$(sed -n 's/^rpm = //p' "$T/b.ini")" 1199 1201
# --- export at the console: rows from now on --------------------------------------------
$TM send-keys -t cm "export results $T/x.csv" Enter
check "export says where" wait_for "export: results to $T/x.csv"
check "export writes rows" retry sh -c "[ \$(tail -n +2 '$T/x.csv' | grep -c '^[0-9]') -ge 3 ]"
check "with the results header" grep -q '^cycle,rpm,estimator,' "$T/x.csv"
# --- half a command, a resize, the rest: it runs -----------------------------------------
$TM send-keys -t cm "sho"
check "half a command" wait_for "crankmon> sho"
$TM resize-window -t cm -x 120 -y 40 2>/dev/null || $TM resize-pane -t cm -x 120 -y 40
check "resized" retry sh -c "$TM capture-pane -p -t cm | sed -n 39p | grep -q '^crankmon> sho'"
$TM send-keys -t cm "w engine" Enter
check "the command typed across the resize runs" wait_for "teeth      118"
check "and nothing of the resize is in it" retry sh -c "! $TM capture-pane -p -t cm | grep -q 'unknown command'"
# --- Tab-Tab shows the matches in the screen, Ctrl-L redraws all of it -------------------
$TM send-keys -t cm "q" C-u "s" Tab Tab
check "Tab-Tab: the matches in the output panel" wait_for "source"
check "no --More--" retry sh -c "! $TM capture-pane -p -t cm | grep -q -- '--More--'"
check "the status line stays on top" retry status_has " cycle "
$TM send-keys -t cm C-l
check "Ctrl-L: the status line" retry status_has " cycle "
check "Ctrl-L: the panels" wait_for "delta omega"
check "Ctrl-L: the prompt above the key bar, with what was typed" \
    retry sh -c "$TM capture-pane -p -t cm | sed -n 39p | grep -q '^crankmon> s'"
$TM send-keys -t cm C-u "quit" Enter
check "quit: status 0" wait_for "crankmon-exited-0"

# the same in a UTF-8 locale, where a resize cut to one byte (0x9A) would land in the line
if locale -a 2>/dev/null | grep -qix 'c.utf-\?8'; then
    start "env LC_ALL=C.UTF-8 TERM=xterm CRANKMON_DATADIR='$T/dd' XDG_STATE_HOME='$T/state' \
        '$CRANKMON' '$T/long'; sleep 60"
    check "UTF-8: started" wait_for " PLAYING cycle "
    $TM send-keys -t cm "sho"
    check "UTF-8: half a command" wait_for "crankmon> sho"
    $TM resize-window -t cm -x 120 -y 40 2>/dev/null || $TM resize-pane -t cm -x 120 -y 40
    check "UTF-8: resized" retry sh -c "$TM capture-pane -p -t cm | sed -n 39p | grep -q '^crankmon> sho'"
    $TM send-keys -t cm "w engine" Enter
    check "UTF-8: the command typed across the resize runs" wait_for "teeth      118"
    $TM send-keys -t cm "q" C-u "quit" Enter
fi

# --- a report under --follow: the screen goes on, the prompt answers -------------------
# (2500 cycles: the report takes a while, during which the live cycles must go on; on a fast
# machine it may end before the next command is typed, whose first key then closes its
# pager: Enter on the empty prompt brings the answer back, as crankmon(1) says)
"$MKREC" "$T/vlong" "$ENGINE" 3000 ticks 1e7 >/dev/null || exit 99
mkdir -p "$T/live"
head -n $((5 + 118 * 2500)) "$T/vlong/speed.csv" >"$T/live/speed.csv"
start "$ENV '$CRANKMON' --follow '$T/live'; echo crankmon-exited-\$?; sleep 60"
check "follow: LIVE" wait_for " LIVE cycle 2499 "
$TM send-keys -t cm "report" Enter
check "report: the job runs, with its progress" wait_for "report: "
$TM send-keys -t cm "lambda 0.98" Enter
check "the prompt answers while it runs" wait_for "lambda=0.98 "
tail -n +$((6 + 118 * 2500)) "$T/vlong/speed.csv" | head -n $((118 * 5)) >>"$T/live/speed.csv"
check "the screen goes on: appended cycles show" wait_for " LIVE cycle 2504 "
retry sh -c "! $TM capture-pane -p -t cm | grep -q 'report: [0-9]*/'" # the job has ended
$TM capture-pane -p -t cm | grep -q "crankmon report: " || $TM send-keys -t cm Enter
check "the report ends with its answer" wait_for "crankmon report: "
check "on the cycles there (2500 to 2505)" \
    retry sh -c "$TM capture-pane -p -t cm | grep -qE '250[0-5] cycles read'"
$TM send-keys -t cm "q" C-u "show params" Enter
check "and the prompt still answers" wait_for "lambda     0.98"
$TM send-keys -t cm "q" C-u "quit" Enter
check "quit after a report under --follow: status 0" wait_for "crankmon-exited-0"

# --- Ctrl-C cancels a running job, not the console --------------------------------------
start "$ENV '$CRANKMON' '$T/vlong'; echo crankmon-exited-\$?; sleep 60"
check "started" wait_for " PLAYING cycle "
$TM send-keys -t cm "report" Enter
check "report: progress in cycles" \
    retry sh -c "$TM capture-pane -p -t cm | grep -qE 'report: [0-9]+/3000 cycles'"
$TM send-keys -t cm C-c
check "Ctrl-C: the report cancelled" wait_for "report: cancelled"
check "the console goes on" retry sh -c "! $TM capture-pane -p -t cm | grep -q crankmon-exited"
$TM send-keys -t cm "quit" Enter
check "quit" wait_for "crankmon-exited-0"

# --- SIGHUP ends the console like SIGTERM: terminal restored, history kept ---------------
start "sh -c 'echo \$\$ >\"$T/pid\"; exec $ENV \"$CRANKMON\" \"$T/long\"'; stty -a >'$T/stty'; sleep 60"
check "started" wait_for " PLAYING cycle "
$TM send-keys -t cm "estimator ge" Enter
check "a command" wait_for "| ge lambda"
kill -HUP "$(cat "$T/pid")"
check "SIGHUP: the terminal is canonical and echoes again" \
    retry sh -c "grep -q '[^-]icanon' '$T/stty' && grep -q '[^-]echo ' '$T/stty'"
check "SIGHUP: the history is saved" grep -qx "estimator ge" "$T/state/crankmon/history"

# --- a terminal that cannot move the cursor is refused in one line ----------------------
start "env LC_ALL=C TERM=dumb CRANKMON_DATADIR='$T/dd' '$CRANKMON' '$T/long'; echo crankmon-exited-\$?; sleep 60"
check "TERM=dumb: refused, status 64" wait_for "crankmon-exited-64"
check "TERM=dumb: why" wait_for "crankmon: the terminal (TERM=dumb) cannot move the cursor"
summary
