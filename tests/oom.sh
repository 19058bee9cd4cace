#!/bin/sh
# oom.sh — memory that runs out (crankmon(1): status 70). A shim (tests/failmalloc.so, by
# LD_PRELOAD) makes malloc, calloc and realloc fail from their Nth call on, for every N of a
# short batch run: each run ends either as if nothing had happened (status 0, the results
# and messages of a run with all its memory) or with status 70 and one line that says what
# ran out; never a crash, never a result row cut or invented, never half a state file.
. "$srcdir/tests/lib.sh"
SHIM=${FAILMALLOC:-$(dirname "$CRANKMON")/../tests/failmalloc.so}
# the sanitizers and valgrind bring their own allocator: a second one would fight theirs
[ -n "${CM_SANITIZE:-}" ] && { echo "sanitizer build: skipped"; exit 77; }
ldd "$CRANKMON" 2>/dev/null | grep -qE 'lib[at]san' && { echo "sanitizer build: skipped"; exit 77; }
[ -n "${LD_PRELOAD:-}" ] && { echo "LD_PRELOAD already in use (valgrind?): skipped"; exit 77; }
[ -f "$SHIM" ] || { echo "no $SHIM: skipped"; exit 77; }
# shim N ARGS...: crankmon with every allocation after the first N failing; status in $st
shim() {
    n=$1
    shift
    CM_FAILMALLOC_AFTER=$n LD_PRELOAD=$SHIM "$CRANKMON" "$@" >"$T/out" 2>"$T/err"
    st=$?
}
# calls ARGS...: how many allocations crankmon ARGS makes when none fails
calls() {
    CM_FAILMALLOC_REPORT=1 LD_PRELOAD=$SHIM "$CRANKMON" "$@" 2>&1 >/dev/null |
        sed -n 's/^failmalloc: \([0-9]*\) calls, 0 failed$/\1/p'
}
n0=$(calls -V)
[ -n "$n0" ] || { echo "the shim does not take here (not glibc?): skipped"; exit 77; }

# three cycles of the bundled recording, with its pressures
mkdir "$T/rec"
head -n $((6 + 118 * 3)) "$srcdir/data/healthy/speed.csv" >"$T/rec/speed.csv"
head -n $((2 + 720 * 3)) "$srcdir/data/healthy/pressure.csv" >"$T/rec/pressure.csv"
run_cm -b -o "$T/ref.csv" "$T/rec"
expect_status 0 "the run with all its memory"
cp "$T/err" "$T/ref.err"
n1=$(calls -b -o "$T/o.csv" "$T/rec")
check "the shim counts the run's allocations ($n0 before the options are read, $n1 in all)" \
    test "${n1:-0}" -gt "$n0"

# sweep FIRST LAST STEP ARGS...: shim N ARGS for N = FIRST, FIRST + STEP, ... LAST; what
# went wrong in $T/bad (one line a run)
sweep() {
    a=$1 b=$2 s=$3
    shift 3
    : >"$T/bad"
    runs=0 ended=0
    n=$a
    while [ "$n" -le "$b" ]; do
        rm -f "$T/o.csv" "$T"/*.ini.* 2>/dev/null
        shim "$n" "$@"
        runs=$((runs + 1))
        what="N=$n status $st: $(head -c 200 "$T/err" | tr '\n' '|')"
        case $st in
        0)
            # as if nothing had happened (a failure worked round: a slower path)
            { cmp -s "$T/o.csv" "$T/ref.csv" && cmp -s "$T/err" "$T/ref.err"; } ||
                echo "$what: status 0 with other results or messages" >>"$T/bad"
            ;;
        70)
            ended=$((ended + 1))
            [ "$(grep -c . "$T/err")" -eq 1 ] && grep -q 'out of memory' "$T/err" ||
                echo "$what: not one line saying what ran out" >>"$T/bad"
            # the rows written are whole and the full run's: its first rows, nothing else
            if [ -f "$T/o.csv" ]; then
                k=$(wc -l <"$T/o.csv")
                head -n "$k" "$T/ref.csv" | cmp -s - "$T/o.csv" ||
                    echo "$what: results not a head of the full run's" >>"$T/bad"
            fi
            ;;
        *) echo "$what: neither 0 nor 70" >>"$T/bad" ;;
        esac
        n=$((n + s))
    done
}

# the allocations of a batch run, every 23rd (the first n0 are the loader's and the
# libraries', before crankmon's main; a cycle makes a few dozen, so that 23 apart the
# three cycles fail at different ones)
sweep "$n0" "$n1" 23 -b -o "$T/o.csv" "$T/rec"
check "batch: $runs runs, $ended ended with status 70, each as it should: $(head -n 5 "$T/bad")" \
    test ! -s "$T/bad"
check "batch: memory ran out in most runs ($ended of $runs)" test "$ended" -gt $((runs / 2))

# the state files: learned and saved with a temporary file and a rename, so a run that
# runs out leaves the old file or the new, never half of one and no temporary file
run_cm -b -c "calibrate save $T/c.ini" -c "baseline learn 2" -c "baseline save $T/b.ini" \
    -o "$T/ref.csv" "$T/rec"
expect_status 0 "calibrate and baseline with all their memory"
cp "$T/err" "$T/ref.err"
cp "$T/c.ini" "$T/c.ref"
cp "$T/b.ini" "$T/b.ref"
n2=$(calls -b -c "calibrate save $T/c.ini" -c "baseline learn 2" -c "baseline save $T/b.ini" \
    -o "$T/o.csv" "$T/rec")
: >"$T/halves"
step=$(((n2 - n0) / 20 + 1))
n=$n0
while [ "$n" -le "$n2" ]; do
    printf 'old\n' >"$T/c.ini"
    printf 'old\n' >"$T/b.ini"
    shim "$n" -b -c "calibrate save $T/c.ini" -c "baseline learn 2" -c "baseline save $T/b.ini" \
        -o "$T/o.csv" "$T/rec"
    for f in c b; do
        grep -qx old "$T/$f.ini" || cmp -s "$T/$f.ini" "$T/$f.ref" ||
            echo "N=$n status $st: $f.ini neither the old file nor the new" >>"$T/halves"
    done
    ls "$T" | grep -qE '^[cb]\.ini\.' && echo "N=$n: a temporary file left" >>"$T/halves"
    case $st in 0 | 65 | 70) ;; *) echo "N=$n: status $st" >>"$T/halves" ;; esac
    rm -f "$T"/[cb].ini.*
    n=$((n + step))
done
check "state files: never half of one, no temporary left: $(head -n 5 "$T/halves")" \
    test ! -s "$T/halves"

# one big allocation refused (a long window's rows): said, status 70
shim 999999999 -b -c "average 2" -o "$T/o.csv" "$T/rec"
expect_status 0 "the shim fails nothing below its count"
CM_FAILMALLOC_ABOVE=100000 LD_PRELOAD=$SHIM "$CRANKMON" -b -o "$T/o.csv" "$T/rec" \
    >/dev/null 2>"$T/err"
st=$?
expect_status 70 "no allocation above 100 kB"
expect_err "out of memory" "no allocation above 100 kB: said"
check "no allocation above 100 kB: one line" test "$(grep -c . "$T/err")" -eq 1
summary
