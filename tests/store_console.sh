#!/bin/sh
# store_console.sh — the console stores by default in $XDG_DATA_HOME/crankmon/history.sqlite
# (one run per recording opened), answers history and a cylinder's trend at the prompt,
# and --no-store stores nothing.
. "$srcdir/tests/lib.sh"
command -v tmux >/dev/null 2>&1 || { echo "tmux missing: skipped"; exit 77; }
command -v sqlite3 >/dev/null || { echo "store_console.sh: sqlite3 is needed" >&2; exit 99; }
TM="tmux -L crankmon-store-$$ -f /dev/null"
trap '$TM kill-server 2>/dev/null; rm -rf "$T"' EXIT
screen() { $TM capture-pane -p -t cm; }
wait_for() { i=0; while [ $i -lt 300 ]; do screen | grep -qF -- "$1" && return 0; sleep 0.1; i=$((i + 1)); done; return 1; }
check() { local d=$1; shift; if "$@"; then ok; else bad "$d"; echo "--- screen:" >&2; screen >&2; echo "---" >&2; fi; }
"$MKREC" "$T/rec" "$ENGINE" 12 ticks 1e7 >/dev/null || exit 99
DB=$XDG_DATA_HOME/crankmon/history.sqlite
start() { # start ARGS: a console session cm
    $TM new-session -d -s cm -x 120 -y 40 \
        "env LC_ALL=C TERM=xterm CRANKMON_DATADIR='$srcdir/share' XDG_STATE_HOME='$T/state' \
         XDG_DATA_HOME='$XDG_DATA_HOME' '$CRANKMON' --cell console1 --rate 0 $*; echo crankmon-exited-\$?; sleep 60"
}
start "'$T/rec'"
check "the recording replays to its end" wait_for "end of the recording: 12 cycles"
$TM send-keys -t cm "open $T/rec" Enter
check "and again" wait_for "end of the recording: 12 cycles"
$TM send-keys -t cm "history" Enter
check "history at the prompt: run 1 with its 12 windows" wait_for "run 1  "
check "history: the per-cylinder IMEP line" wait_for "IMEP [MPa]     1L 0."
check "history: run 2" wait_for "run 2  "
$TM send-keys -t cm "history 3L" Enter
check "history 3L: the trend, one line a run with its bar" wait_for "3L IMEP 0."
check "history 3L: the bar" wait_for "|######"
$TM send-keys -t cm "store" Enter
check "store: which store and cell" wait_for "store: $DB (cell console1)"
$TM send-keys -t cm "quit" Enter
check "quit: status 0" wait_for "crankmon-exited-0"
check "the default store exists" test -f "$DB"
check "two runs (open made the second)" test "$(sqlite3 "$DB" 'SELECT COUNT(*) FROM runs')" -eq 2
check "each with its 12 windows, and ended" \
    test "$(sqlite3 "$DB" 'SELECT COUNT(*) FROM windows GROUP BY run_id' | tr '\n' ' ')$(sqlite3 "$DB" 'SELECT COUNT(ended_utc) FROM runs')" = "12 12 2"
check "the cell's name" test "$(sqlite3 "$DB" 'SELECT name FROM cells')" = console1
$TM kill-session -t cm
rm -f "$DB"*
start --no-store "'$T/rec'"
check "--no-store: the recording replays" wait_for "end of the recording: 12 cycles"
$TM send-keys -t cm "history" Enter
check "--no-store: history says there is no store" wait_for "history: no store"
$TM send-keys -t cm "quit" Enter
check "--no-store: status 0" wait_for "crankmon-exited-0"
check "--no-store: no store made" test ! -e "$DB"
summary
