#!/bin/sh
# bad_corpus.sh — the kept bad-input corpus (tests/bad, made by tests/bad/make-corpus.sh):
# each recording gets its exit status and its messages, "FILE:LINE: what is wrong", and the
# good cycles of it still give their rows of results.
. "$srcdir/tests/lib.sh"
n=0
for d in "$srcdir"/tests/bad/*/; do
    d=${d%/}
    name=$(basename "$d")
    [ -f "$d/expect" ] || continue
    n=$((n + 1))
    run_cm -b -o "$T/$name.csv" "$d"
    want=$(sed -n 's/^status //p' "$d/expect")
    expect_status "$want" "$name"
    rows=$(sed -n 's/^rows //p' "$d/expect")
    if [ "$rows" -gt 0 ]; then
        expect_rows "$T/$name.csv" "$rows" "$name: the good cycles"
    else
        check "$name: no results" test "$(tail -n +2 "$T/$name.csv" 2>/dev/null | grep -c .)" -eq 0
    fi
    sed -n 's/^message //p' "$d/expect" >"$T/msgs"
    while IFS= read -r m; do
        case $m in
        speed.csv:* | pressure.csv:*) m="$d/$m" ;;
        esac
        expect_err "$m" "$name"
    done <"$T/msgs"
    # one line each, none without a file to name
    check "$name: every message names the recording" \
        test -z "$(grep -v "^$d" "$T/err" | grep -v '^crankmon: ')"
done
check "the corpus is there ($n cases)" test "$n" -ge 20
summary
