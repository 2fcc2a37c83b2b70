#!/usr/bin/env bash
# One check of the `ratchet` command line per call: cli_checks.sh CHECK RATCHET WORKDIR
set -u
check=$1 ratchet=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
case $check in
  sample_writes_polygons)
    "$ratchet" sample -o "$work/s" >"$work/out.txt" || fail "sample exited $?"
    [ -s "$work/s/polygons.csv" ] && [ -s "$work/s/sample.json" ] || fail "missing output files"
    head -3 "$work/s/polygons.csv" | grep -q '^seed,grain,vertex,x,y$' || fail "no CSV header"
    # 400 grains, every one listed
    n=$(grep -v '^#' "$work/s/polygons.csv" | tail -n +2 | cut -d, -f2 | sort -u | wc -l)
    [ "$n" = 400 ] || fail "expected 400 grains, found $n"
    ls "$work/s" | grep -q tmp && fail "temporary file left behind"
    exit 0 ;;
  sample_statistics_beside_paper)
    "$ratchet" sample --seeds 3 -o "$work/s" >"$work/out.txt" || fail "sample exited $?"
    grep -q "98.7 % (paper)" "$work/out.txt" || fail "paper column missing"
    grep -Eq "area std dev \(l\^2\) +0\.2[0-9]+" "$work/out.txt" || fail "area std missing"
    exit 0 ;;
  bad_usage_exits_2)
    for args in "sample --nx 0" "sample --bogus" "frobnicate" "bench" "sample --nx abc" "bench contacts --pairs 1"; do
      # shellcheck disable=SC2086
      "$ratchet" $args >"$work/out.txt" 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] || fail "'ratchet $args' exited $rc, expected 2"
      [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "'ratchet $args' printed $(wc -l <"$work/err.txt") error lines, expected 1"
    done
    # An output directory that cannot be created is a failed run (1), not bad usage.
    touch "$work/file"
    "$ratchet" sample -o "$work/file/sub" >/dev/null 2>&1
    [ $? -eq 1 ] || fail "unwritable output should exit 1"
    exit 0 ;;
  version)
    "$ratchet" --version | grep -Eq '^ratchet [0-9]+\.[0-9]+\.[0-9]+$' || fail "no version line"
    exit 0 ;;
  bench_contacts_prints_all)
    "$ratchet" bench contacts --pairs 200 --reps 3 >"$work/out.txt" || fail "bench exited $?"
    grep -q "(a) ratchet clipper" "$work/out.txt" && grep -q "(b) world-frame" "$work/out.txt" || fail "rows missing"
    grep -q "(c) Box2D" "$work/out.txt" || fail "Box2D row missing"
    exit 0 ;;
  *) fail "unknown check $check" ;;
esac
