#!/usr/bin/env bash
# Checks of `ratchet bench accuracy` as a user calls it (issue 7), on assets/scenes/paper_small.toml
# with the quick grid (the study's numbers are checked by tests/app/test_accuracy.cpp):
#   accuracy_checks.sh CHECK RATCHET WORKDIR SOURCE_DIR
set -u
check=$1 ratchet=$2 work=$3 src=$4
scene=$src/assets/scenes/paper_small.toml
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
rows() { grep -v '^#' "$1" | tail -n +2; }  # data rows of a CSV
col() { grep -v '^#' "$1" | head -1 | tr ',' '\n' | grep -nx "$2" | cut -d: -f1; }  # column number by name
case $check in
  accuracy_writes_table_plot_recommendation)
    "$ratchet" bench accuracy "$scene" --quick --cycles 1 --hold 20 -o "$work/A" >"$work/out1.txt" 2>"$work/err1.txt" ||
      fail "exited $?: $(cat "$work/err1.txt")"
    for f in accuracy.csv accuracy.md pareto.png pareto.csv prepared.bin; do [ -s "$work/A/$f" ] || fail "$f missing"; done
    grep -q '^Recommendation (tolerance 1 % on gamma_K): ' "$work/out1.txt" || fail "no recommendation printed"
    # The quick grid: 3 dt x 2 integrators at t0 = 100, Gear-5 dt = 0.1 at t0 = 200, skin 0.02, and the
    # reference (Gear-5, dt 0.025, t0 200) -> 9 settings.
    [ "$(rows "$work/A/accuracy.csv" | wc -l)" -eq 9 ] || fail "expected 9 settings, got $(rows "$work/A/accuracy.csv" | wc -l)"
    [ "$(ls "$work/A/settings" | wc -l)" -eq 9 ] || fail "expected 9 cached settings"
    c_ref=$(col "$work/A/accuracy.csv" reference) c_rec=$(col "$work/A/accuracy.csv" recommended)
    c_err=$(col "$work/A/accuracy.csv" err_gamma) c_par=$(col "$work/A/accuracy.csv" pareto)
    [ "$(rows "$work/A/accuracy.csv" | awk -F, -v c=$c_ref '$c==1' | cut -d, -f1)" = "gear5_dt0.025_t0200_skin0.1" ] ||
      fail "the reference is not Gear-5 at the smallest dt and the longest t0"
    rows "$work/A/accuracy.csv" | awk -F, -v c=$c_ref -v e=$c_err '$c==1 && $e!=0 {exit 1}' || fail "the reference's error is not 0"
    # The recommended row is within the tolerance and on the front; the Markdown table says the same.
    rows "$work/A/accuracy.csv" | awk -F, -v c=$c_rec -v e=$c_err -v p=$c_par '$c==1 {n++; if ($e>0.01 || $p!=1) exit 1} END {exit n!=1}' ||
      fail "the recommended row is not one row within 1 % on the front"
    grep -q 'recommended |$' "$work/A/accuracy.md" || fail "accuracy.md does not mark the recommendation"
    head -c 8 "$work/A/pareto.png" | od -An -tx1 | grep -q '89 50 4e 47' || fail "pareto.png is not a PNG"
    grep -q 'Pareto front' "$work/A/pareto.csv" || fail "pareto.csv has no front"
    # A second invocation reuses every setting and writes the same table (but for the cached column).
    "$ratchet" bench accuracy "$scene" --quick --cycles 1 --hold 20 -o "$work/A" >"$work/out2.txt" 2>&1 || fail "second run exited $?"
    [ "$(grep -c '^  .* (cached) ' "$work/out2.txt")" -eq 9 ] || fail "the second run did not reuse all 9 settings"
    grep -q 'preparing the sample' "$work/out2.txt" && fail "the second run prepared the sample again"
    c_cached=$(col "$work/A/accuracy.csv" cached)
    rows "$work/A/accuracy.csv" | awk -F, -v c=$c_cached '$c!=1 {exit 1}' || fail "rows not marked cached"
    cp "$work/A/accuracy.csv" "$work/second.csv"
    # A setting whose file was cut short (a killed run) is run again, the others reused.
    f=$(ls "$work/A/settings" | head -1)
    head -n 5 "$work/A/settings/$f" >"$work/cut" && mv "$work/cut" "$work/A/settings/$f"
    "$ratchet" bench accuracy "$scene" --quick --cycles 1 --hold 20 -o "$work/A" >"$work/out3.txt" 2>&1 || fail "third run exited $?"
    [ "$(grep -c '^  .* (cached) ' "$work/out3.txt")" -eq 8 ] || fail "the cut setting was not run again"
    # Everything but the timing and the cached flag is the same as before.
    strip() { rows "$1" | cut -d, -f1-8,11-23,25; }  # not s_per_cycle, us_per_step, pareto, recommended, cached
    [ "$(strip "$work/second.csv")" = "$(strip "$work/A/accuracy.csv")" ] || fail "the rerun setting measured something else"
    # Another K is another study: nothing reused.
    "$ratchet" bench accuracy "$scene" --quick --cycles 2 --hold 20 -o "$work/A" --integrators gear5 >"$work/out4.txt" 2>&1 ||
      fail "K = 2 run exited $?"
    grep -q '^  .* (cached) ' "$work/out4.txt" && fail "settings of K = 1 were reused for K = 2"
    # Another thread count is another study: its costs are not mixed with these.
    "$ratchet" bench accuracy "$scene" --quick --cycles 2 --hold 20 -o "$work/A" --integrators gear5 --threads 2 >"$work/out5.txt" 2>&1 ||
      fail "2-thread run exited $?"
    grep -q '^  .* (cached) ' "$work/out5.txt" && fail "settings measured on 1 thread were reused for 2"
    # The quick study's longest t0 is not enough for 1 %: said, and the recommendation says so.
    grep -q '^WARNING: the reference is not converged in t0' "$work/out1.txt" || fail "no t0 convergence warning: $(grep -i quasi "$work/out1.txt")"
    grep -q '^Recommendation .*not converged in t0' "$work/out1.txt" || fail "the recommendation does not say it"
    exit 0 ;;
  accuracy_bad_usage_exits_2)
    expect2() {  # expect2 NAME ARGS...: exit code 2 and one line on stderr
      local name=$1; shift
      "$ratchet" "$@" >"$work/$name.out" 2>"$work/$name.err"; local rc=$?
      [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2"
      [ "$(wc -l <"$work/$name.err")" -eq 1 ] || fail "$name: stderr is not one line: $(cat "$work/$name.err")"
    }
    expect2 tolerance bench accuracy "$scene" --tolerance abc -o "$work/x"
    expect2 tolerance_5 bench accuracy "$scene" --tolerance 5 -o "$work/x"
    grep -q "'5' is 500 %" "$work/tolerance_5.err" || fail "tolerance 5: $(cat "$work/tolerance_5.err")"
    expect2 hold_scene_dt bench accuracy "$scene" --dt 0.05 --t0 100 --skin 0.1 --integrators gear5 --hold 0.05 -o "$work/x"
    grep -q 'whole number of steps of dt = 0.1' "$work/hold_scene_dt.err" || fail "hold vs the scene's dt: $(cat "$work/hold_scene_dt.err")"
    expect2 no_protocol bench accuracy "$src/assets/scenes/impact.toml" -o "$work/x"
    expect2 integrator bench accuracy "$scene" --integrators rk4 -o "$work/x"
    expect2 not_whole bench accuracy "$scene" --dt 0.03 -o "$work/x"
    expect2 no_scene bench accuracy
    grep -q 'whole number of steps' "$work/not_whole.err" || fail "not_whole: $(cat "$work/not_whole.err")"
    grep -q 'no \[protocol\]' "$work/no_protocol.err" || fail "no_protocol: $(cat "$work/no_protocol.err")"
    exit 0 ;;
  *) fail "unknown check $check" ;;
esac
