#!/bin/sh
# complete.sh — help and Tab completion of the commands: help lists every command with its
# usage and a one-line text under it, help COMMAND explains one; at the console's prompt Tab
# completes the command names and their fixed words (view's views, the cylinders' labels for
# view cylinder and history, model's models, bell's on/off, ...).
. "$srcdir/tests/lib.sh"
CMDS="view events bell commission model store history"

# --- help ---------------------------------------------------------------------------------
run_cm -b -c help -c quit
expect_status 0 "help"
H=$T/help
cp "$T/out" "$H"
for c in $CMDS; do
    # its usage starts a line; the next line is its text, indented, one line
    u=$(grep -n "^$c\( \|\$\)" "$H" | head -1 | cut -d: -f1)
    check "help lists $c" test -n "$u"
    [ -n "$u" ] || continue
    check "help: $c's text under its usage ($(sed -n "$((u + 1))p" "$H"))" \
        sh -c "sed -n '$((u + 1))p' '$H' | grep -qE '^    [a-z(]'"
    check "help: $c's text is one line" \
        sh -c "sed -n '$((u + 2))p' '$H' | grep -qvE '^ '"
    run_cm -b -c "help $c" -c quit
    expect_status 0 "help $c"
    check "help $c: its usage and its text, two lines" \
        sh -c "test \"\$(wc -l <'$T/out')\" -eq 2 && head -1 '$T/out' | grep -q '^$c'"
done
check "help: every line a usage or its text, two lines a command" \
    awk 'NR % 2 == 1 && /^ / { bad++ } NR % 2 == 0 && !/^    [^ ]/ { bad++ } END { exit bad || NR < 40 }' "$H"
run_cm -b -c "help view" -c quit
check "help view names every view" grep -q "overview, cylinders, cylinder N, trend, events" "$T/out"
run_cm -b -c "help nosuch" -c quit
expect_status 65 "help of no command"
expect_err "help: no command 'nosuch'" "help of no command says so"

# --- Tab at the prompt ----------------------------------------------------------------------
command -v tmux >/dev/null 2>&1 || { summary; exit; }
mkdir -p "$T/state"
. "$srcdir/tests/tmux.sh"
$TM new-session -d -s cm -x 80 -y 24 \
    "env LC_ALL=C TERM=xterm CRANKMON_DATADIR='$srcdir/share' XDG_STATE_HOME='$T/state' \
     '$CRANKMON' --no-store -c pause '$srcdir/data/healthy'; sleep 60"
check "the console" wait_for "crankmon>"
# tab WHAT KEYS... TEXT: after the keys (C-u first), the screen shows TEXT
tab() {
    what=$1
    shift
    $TM send-keys -t cm C-u
    while [ $# -gt 1 ]; do
        $TM send-keys -t cm "$1"
        shift
    done
    check "Tab: $what" wait_for "$1"
}
# the matches, in readline's order (sorted), in the output panel (right of its '|'), over
# its rows when they need more than one
matches() { retry sh -c "$TM capture-pane -p -t cm | sed 's/^.*|//' | tr '\n' ' ' | grep -qE ' $1 '"; }
tab "a command's name" "vi" Tab "crankmon> view"
$TM send-keys -t cm Tab Tab
check "view Tab Tab: the views" matches "cylinder +cylinders +events +overview +trend"
tab "a view" "view ov" Tab "crankmon> view overview"
tab "view cylinder's cylinder" "view cylinder 2" "crankmon> view cylinder 2"
$TM send-keys -t cm Tab Tab
check "view cylinder 2 Tab Tab: the labels of bank 2" matches "2L +2R"
tab "model" "mode" Tab "crankmon> model"
$TM send-keys -t cm Tab Tab
check "model Tab Tab: thesis, combustion" matches "combustion +thesis"
tab "model th" "model th" Tab "crankmon> model thesis"
tab "bell" "bel" Tab "crankmon> bell"
$TM send-keys -t cm Tab
check "bell Tab: what on and off begin with" wait_for "crankmon> bell o"
$TM send-keys -t cm Tab Tab
check "bell Tab Tab: on, off" matches "off +on"
tab "events off" "events o" Tab "crankmon> events off"
tab "store off" "store of" Tab "crankmon> store off"
tab "commission" "commi" Tab "crankmon> commission"
tab "commission save" "commission s" Tab "crankmon> commission save"
tab "history" "hist" Tab "crankmon> history"
tab "history's cylinder" "history 3" "crankmon> history 3"
$TM send-keys -t cm Tab Tab
check "history 3 Tab Tab: the labels" matches "3L +3R"
tab "history 1L" "history 1L" Tab "crankmon> history 1L"
tab "help's command" "help commi" Tab "crankmon> help commission"
$TM send-keys -t cm C-u "help bell" Enter
check "help bell at the prompt: its text" wait_for "ring the terminal's bell at each fault onset"
$TM send-keys -t cm C-u "quit" Enter
summary
