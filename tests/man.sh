#!/bin/sh
# man.sh — the manual pages render without a single warning (groff -man -ww).
. "$srcdir/tests/lib.sh"
command -v groff >/dev/null 2>&1 || { echo "groff missing: skipped"; exit 77; }
pages="crankmon.1 crankmon-sim.1 crankmon-engine.5 crankmon-files.5 crankmon-model.7"
for page in $pages; do
    LC_ALL=C groff -man -ww -z "$srcdir/man/$page" >"$T/w" 2>&1
    check "man/$page renders without warnings: $(head -c 300 "$T/w")" test ! -s "$T/w"
    # SEE ALSO names every other page
    sed -n '/^\.SH SEE ALSO/,/^\.SH /p' "$srcdir/man/$page" | sed 's/\\-/-/g' >"$T/see"
    for other in $pages; do
        [ "$other" = "$page" ] && continue
        ref="${other%.*} (${other##*.})"
        check "man/$page: SEE ALSO names $ref" grep -qF ".BR $ref" "$T/see"
    done
    check "man/$page is installed (dist_man_MANS)" grep -q "man/$page" "$srcdir/Makefile.am"
done
# the model page cites the thesis by its public reference
check "crankmon-model(7) cites the thesis" grep -q "University of British Columbia, 1995" \
    "$srcdir/man/crankmon-model.7"
# nothing in the source tree points outside it (the design notes, the thesis's text): the
# tracked files in a git checkout, every file of the tarball otherwise (its build left out)
up=".."; sh_="/shared"; md_=".md"; thesis="seed/""000_"
if [ "$(cd "$srcdir" && git rev-parse --show-toplevel 2>/dev/null)" = "$(cd "$srcdir" && pwd -P)" ]; then
    (cd "$srcdir" && git ls-files -z | xargs -0 grep -I -l -F -e "$up$sh_" -e "/work$sh_" \
        -e "MODEL$md_" -e "FORMATS$md_" -e "STYLE$md_" -e "$thesis" -- 2>/dev/null) >"$T/out-refs"
else
    (cd "$srcdir" && find . \( -path ./_build -o -path ./_inst -o -name '*.log' -o -name '*.trs' \
        -o -name autom4te.cache \) -prune -o -type f -print0 |
        xargs -0 grep -I -l -F -e "$up$sh_" -e "/work$sh_" -e "MODEL$md_" -e "FORMATS$md_" \
            -e "STYLE$md_" -e "$thesis" -- 2>/dev/null) >"$T/out-refs"
fi
check "no file names a path outside the tree: $(tr '\n' ' ' <"$T/out-refs")" test ! -s "$T/out-refs"
# every long option of --help is in the manual
"$CRANKMON" --help | grep -o -- '--[a-z][a-z-]*' | sort -u >"$T/opts"
while read -r opt; do
    check "crankmon(1) documents $opt" grep -q -- "$(echo "$opt" | sed 's/-/\\\\-/g')" \
        "$srcdir/man/crankmon.1"
done <"$T/opts"
check "help lists options" test -s "$T/opts"
"$CRANKMON_SIM" --help | grep -o -- '--[a-z][a-z-]*' | sort -u >"$T/simopts"
while read -r opt; do
    check "crankmon-sim(1) documents $opt" grep -q -- "$(echo "$opt" | sed 's/-/\\\\-/g')" \
        "$srcdir/man/crankmon-sim.1"
done <"$T/simopts"
summary
