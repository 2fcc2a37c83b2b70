#!/usr/bin/env bash
# Checks of the experiment as `ratchet run` runs it (issue 4), on assets/scenes/paper_small.toml:
#   experiment_checks.sh CHECK RATCHET WORKDIR SOURCE_DIR
set -u
check=$1 ratchet=$2 work=$3 src=$4
scene=$src/assets/scenes/paper_small.toml
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
json_field() { sed -n "s/^  \"$2\": \(.*\),\$/\1/p" "$1/run.json"; }
rows() { grep -v '^#' "$1" | tail -n +2; }  # data rows of a CSV
# Whether some process has $1 in its command line (read from /proc: see the sweep check).
running() {
  local f c
  for f in /proc/[0-9]*/cmdline; do
    c=$(tr '\0' ' ' <"$f" 2>/dev/null) || continue
    [[ $c == *"$1"* ]] && return 0
  done
  return 1
}
p0=0.001 t0=200 dt=0.1 spc=4000            # paper_small.toml: a cycle is 2 t0 / dt steps
case $check in
  experiment_stages_and_tables)
    "$ratchet" run "$scene" -o "$work/A" >"$work/out.txt" 2>"$work/err.txt" || fail "run exited $?: $(cat "$work/err.txt")"
    for st in settle compress cycle; do grep -q "^stage $st ($st) done at step" "$work/out.txt" || fail "stage $st not reported"; done
    for f in series cycles cycle_contacts tracked; do [ -s "$work/A/$f.csv" ] || fail "$f.csv missing"; done
    [ -z "$(find "$work/A" -name '*.partial' -o -name '*.tmp.*')" ] || fail "working files left behind"
    # The compressed state: the last row of the compress stage has every wall within 1 % of p0.
    rows "$work/A/series.csv" | awk -F, -v p0=$p0 '$3=="compress" {last=$0} END {
      n=split(last, f, ","); for (k=9; k<=12; k++) { r=f[k]/p0; if (r<0.99 || r>1.01) { print "wall stress " f[k]; exit 1 } } }' ||
      fail "compressed state not within 1 % of p0"
    # The applied σ1 is the loading formula at the row's time in the stage, σ2 = p0; the measured top-wall
    # stress follows it within 10 % of the amplitude √2 Δσ (a quasi-static wall).
    start=$(rows "$work/A/cycles.csv" | head -1 | cut -d, -f1)
    rows "$work/A/series.csv" | awk -F, -v p0=$p0 -v t0=$t0 -v dt=$dt -v s0="$start" '$3=="cycle" {
        t=($1-s0)*dt; f=p0 + sqrt(2)/2*0.6*p0*(1-cos(3.141592653589793*t/t0));
        if ((d=$5-f) < 0) d=-d; if (d > 1e-15) { print "sigma1 " $5 " formula " f; bad=1 }
        if ($6 != p0) { print "sigma2 " $6; bad=1 }
        if ((m=$10-$5) < 0) m=-m; if (m > 0.1*sqrt(2)*0.6*p0) { print "measured " $10 " applied " $5; bad=1 } }
      END { exit bad }' || fail "loading does not follow the formula"
    # cycles.csv: N = 0..3, each row at the stage start + N cycles, where the series says σ1 = p0.
    [ "$(rows "$work/A/cycles.csv" | cut -d, -f2 | tr '\n' ' ')" = "0 1 2 3 " ] || fail "cycles.csv rows are not N = 0..3"
    rows "$work/A/cycles.csv" | while IFS=, read -r step n t s1 rest; do
      [ "$step" -eq $((start + n * spc)) ] || fail "cycle $n at step $step, expected $((start + n * spc))"
      awk -v s="$s1" -v p0=$p0 'BEGIN {d=s-p0; exit !(d < 1e-15 && d > -1e-15)}' || fail "cycle $n row not at the unloaded state (sigma1 = $s1)"
    done || exit 1
    # Δγ_N = γ_N − γ_{N−1}; Φ between 0.5 and 1.
    rows "$work/A/cycles.csv" | awk -F, 'NR>1 { d=$5-g-$6; if (d<0) d=-d; if (d>1e-12) exit 1 } { g=$5; if ($8<0.5 || $8>1) exit 1 }' ||
      fail "cycles.csv: dgamma is not the difference of gamma, or phi out of range"
    # With a phase the boundary is not unloaded: every row, the last one too, holds the formula's σ1 there.
    sed 's/^amplitude = 0.6 .*/amplitude = 0.6\nphase = 1.5707963267948966/' "$scene" >"$work/phase.toml"
    "$ratchet" run "$work/phase.toml" -o "$work/Ph" >/dev/null 2>&1 || fail "phase run exited $?"
    [ "$(rows "$work/Ph/cycles.csv" | wc -l)" -eq 4 ] || fail "phase run: not 4 cycle rows"
    rows "$work/Ph/cycles.csv" | awk -F, -v p0=$p0 'BEGIN { f=p0 + sqrt(2)/2*0.6*p0*(1-cos(1.5707963267948966)) }
      { if ((d=$4-f) < 0) d=-d; if (d > 1e-15) { print "N " $2 " sigma1 " $4 " formula " f; bad=1 } } END { exit bad }' ||
      fail "phase run: cycles.csv sigma1 is not the formula at the boundaries"
    exit 0 ;;
  experiment_auto_tracked_slid)
    "$ratchet" run "$scene" -o "$work/A" >/dev/null 2>&1 || fail "run exited $?"
    tracked=$(json_field "$work/A" tracked)
    [ "$tracked" != "[]" ] && [ -n "$tracked" ] || fail "no tracked contacts"
    # ≥ 100 samples per cycle of every tracked contact that lasted the cycle.
    n=$(rows "$work/A/tracked.csv" | awk -F, '$3==1' | cut -d, -f5,6 | sort | uniq -c | awk '{print $1}' | sort -n | tail -1)
    [ "${n:-0}" -ge 100 ] || fail "only $n samples in cycle 1"
    # Their slip over the first cycle, Σ|Δξ| between samples, is at least the net |Δξ| over that cycle
    # (cycle_contacts.csv, N = 1) of every contact that was not chosen: they are the ones that slid most.
    # (A change across a break of the contact, formed = 1, is memory lost, not slip.)
    min_chosen=$(rows "$work/A/tracked.csv" | awk -F, '$3==0 || ($3==1 && $4==2) {k=$5":"$6; if ((k in x) && $14==0) s[k]+=($12>x[k]?$12-x[k]:x[k]-$12); x[k]=$12}
      END {m=1e300; for (k in s) if (s[k]<m) m=s[k]; print m}')
    chosen=$(rows "$work/A/tracked.csv" | cut -d, -f5,6 | sort -u | tr '\n' ' ')
    max_other=$(rows "$work/A/cycle_contacts.csv" | awk -F, -v c="$chosen" '$2==1 && $4 ~ /^[0-9]+$/ && $12!="" {
      if (index(" " c, " " $3 "," $4 " ")) next; d=$12<0?-$12:$12; if (d>m) m=d } END {print m+0}')
    awk -v a="$min_chosen" -v b="$max_other" 'BEGIN {exit !(a > 0 && a >= b)}' ||
      fail "tracked contacts slid $min_chosen, another contact $max_other"
    # Contacts that open and close again: with 40 tracked, some do. For each tracked contact and
    # cycle N, dxi in cycle_contacts.csv is empty if it broke during the cycle (a formed = 1 row in
    # 2(N-1) < t/t0 <= 2N), and else xi at the cycle's end less xi at its start.
    sed 's/^track_auto = 2$/track_auto = 40/' "$scene" >"$work/many.toml"
    "$ratchet" run "$work/many.toml" -o "$work/M" >/dev/null 2>&1 || fail "40 tracked: run exited $?"
    [ "$(rows "$work/M/tracked.csv" | awk -F, '$14==1' | wc -l)" -ge 1 ] || fail "no tracked contact broke: the check below says nothing"
    rows "$work/M/tracked.csv" >"$work/M/t.rows"
    rows "$work/M/cycle_contacts.csv" | awk -F, -v rows="$work/M/t.rows" '
      BEGIN { while ((getline line < rows) > 0) { split(line, f, ","); k=f[5]":"f[6]; t=f[4]+0
                if (t == int(t) && t % 2 == 0) xi[k, t/2]=f[12]
                if (f[14]==1) broke[k, int((t + 1.999999) / 2)]=1 } }
      $2 >= 1 && $4 ~ /^[0-9]+$/ { k=$3":"$4; n=$2
        if (!((k, n) in xi) || !((k, n-1) in xi)) next; checked++
        if ((k, n) in broke) { if ($12 != "") { print k " broke in cycle " n " but dxi = " $12; bad=1 }; breaks++ }
        else { d=$12-(xi[k,n]-xi[k,n-1]); if (d<0) d=-d; if ($12=="" || d > 1e-15) { print k " cycle " n ": dxi " $12; bad=1 } } }
      END { if (!checked || !breaks) { print "checked " checked ", breaks " breaks; bad=1 }; exit bad }' ||
      fail "dxi of contacts that broke, or of those that did not"
    # The breaks are found per thread: the same tables on two threads.
    "$ratchet" run "$work/many.toml" -o "$work/M2" --threads 2 >/dev/null 2>&1 || fail "40 tracked, 2 threads: run exited $?"
    for f in tracked.csv cycle_contacts.csv; do cmp -s "$work/M/$f" "$work/M2/$f" || fail "$f differs on 2 threads"; done
    exit 0 ;;
  experiment_choice_at_last_cycle)
    # The tracked contacts chosen at the end of the run's last cycle (track_select_cycles = 1 and one
    # cycle): the protocol has ended by then. This used to divide by the cycle length of no stage.
    "$ratchet" run "$scene" -o "$work/A" --cycles 1 >/dev/null 2>"$work/err.txt" || fail "run exited $?: $(cat "$work/err.txt")"
    tracked=$(json_field "$work/A" tracked)
    [ "$tracked" != "[]" ] && [ -n "$tracked" ] || fail "no tracked contacts"
    # Every row is of cycle 0 (the first cycle's samples) or 1 (the state at its end), as taken.
    [ "$(rows "$work/A/tracked.csv" | wc -l)" -ge 100 ] || fail "too few tracked rows"
    rows "$work/A/tracked.csv" | awk -F, '$3 != 0 && $3 != 1 {exit 1}' || fail "a tracked row outside cycles 0-1"
    exit 0 ;;
  experiment_resume_identical)
    "$ratchet" run "$scene" -o "$work/A" >/dev/null 2>&1 || fail "run A exited $?"
    start=$(rows "$work/A/cycles.csv" | head -1 | cut -d, -f1)
    # B is killed half-way through cycle 2 (after the tracking window), then resumed; C is killed
    # inside the window of cycle 1, before any checkpoint of the cycling stage.
    "$ratchet" run "$scene" -o "$work/B" --stop-after $((start + spc + spc / 2)) >/dev/null 2>&1 || fail "run B exited $?"
    "$ratchet" run "$scene" -o "$work/C" --stop-after $((start + spc / 3)) >/dev/null 2>&1 || fail "run C exited $?"
    # Read before they are resumed (run.json: running), their tables are what they had at their last
    # checkpoint: figures and serve say so.
    "$ratchet" figures "$work/B" >/dev/null 2>"$work/err.txt" || fail "figures of B exited $?"
    grep -q 'figures: warning: .*still running' "$work/err.txt" || fail "figures of an unfinished run: no warning: $(cat "$work/err.txt")"
    rm -rf "$work/B/figures"
    timeout -s INT 3 "$ratchet" serve "$work/C" --port 0 >/dev/null 2>"$work/err.txt"
    grep -q 'serve: warning: .*still running' "$work/err.txt" || fail "serve of an unfinished run: $(cat "$work/err.txt")"
    stages() { grep '"stages_done"' "$1/run.json" | grep -o 'stage [a-z]* ([a-z]*) done at step [0-9]*' | tr '\n' ';'; }
    [ "$(stages "$work/A" | tr -cd ';' | wc -c)" -eq 4 ] || fail "run A: stages_done does not list its 4 stages: $(stages "$work/A")"
    # A checkpoint of another run of the same grains (here of --cycles 1) in B's place is refused.
    cp -a "$work/B" "$work/E"
    "$ratchet" run "$scene" -o "$work/E1" --cycles 1 >/dev/null 2>&1 || fail "run E1 exited $?"
    cp "$work/E1/checkpoint.bin" "$work/E/checkpoint.bin"
    "$ratchet" run --resume "$work/E" >/dev/null 2>"$work/err.txt"
    rc=$?
    [ $rc -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'a checkpoint of another run' "$work/err.txt" ||
      fail "another run's checkpoint: exit $rc, $(cat "$work/err.txt")"
    # G stopped at the end of compress, as if killed after run.json and before checkpoint.bin were
    # renamed there (run.json first): checkpoint.bin is still the one of the end of settle. The resumed
    # run lists each stage once.
    compressed=$(stages "$work/A" | grep -o 'stage compress (compress) done at step [0-9]*' | grep -o '[0-9]*$')
    "$ratchet" run "$scene" -o "$work/G" --stop-after "$compressed" >/dev/null 2>&1 || fail "run G exited $?"
    cp "$work/G/stage-settle.bin" "$work/G/checkpoint.bin"
    "$ratchet" run --resume "$work/G" >"$work/G.out" 2>&1 || fail "resume G exited $?: $(cat "$work/G.out")"
    [ "$(stages "$work/A")" = "$(stages "$work/G")" ] || fail "G: stages_done $(stages "$work/G"), expected $(stages "$work/A")"
    for f in series cycles cycle_contacts tracked; do cmp -s "$work/A/$f.csv" "$work/G/$f.csv" || fail "G: $f.csv differs after resume"; done
    for r in B C; do
      printf '99999999,1,2,3' >>"$work/$r/tracked.csv.partial"  # a torn line of a killed run
      # B as `run --resume SCENE -o DIR`, C as `run --resume DIR` (the scene from its run.json).
      if [ $r = B ]; then args=("$scene" -o "$work/$r"); else args=("$work/$r"); fi
      "$ratchet" run --resume "${args[@]}" >"$work/$r.out" 2>&1 || fail "resume $r exited $?: $(cat "$work/$r.out")"
      for f in series cycles cycle_contacts tracked; do cmp -s "$work/A/$f.csv" "$work/$r/$f.csv" || fail "$r: $f.csv differs after resume"; done
      [ "$(json_field "$work/A" state_hash)" = "$(json_field "$work/$r" state_hash)" ] || fail "$r: state hash differs"
      # run.json lists every stage of the run once, as the uninterrupted run's does.
      [ "$(stages "$work/A")" = "$(stages "$work/$r")" ] || fail "$r: stages_done $(stages "$work/$r"), expected $(stages "$work/A")"
    done
    # The automatic choice writes the tracked rows of its window (from the start of cycling, the last
    # checkpoint's step) at the end of cycle 1; with enough of them (over 1 MB) they are on disk before
    # the next checkpoint (cycle 50 here). D stopped after the choice and resumed from the start of
    # cycling keeps none of those rows: it writes them again, once.
    sed -e 's/^track_auto = 2$/track_auto = 10/' -e 's/^track_samples_per_cycle = 200$/track_samples_per_cycle = 1000/' \
      -e 's/^\[measure\]$/[run]\ncheckpoint_cycles = 50\n\n[measure]/' "$scene" >"$work/track50.toml"
    grep -q '^checkpoint_cycles = 50' "$work/track50.toml" && grep -q '^track_auto = 10' "$work/track50.toml" || fail "track50.toml not made"
    "$ratchet" run "$work/track50.toml" -o "$work/T" >/dev/null 2>&1 || fail "run T exited $?"
    "$ratchet" run "$work/track50.toml" -o "$work/D" --stop-after $((start + spc + spc / 2)) >/dev/null 2>&1 || fail "run D exited $?"
    [ "$(rows "$work/D/tracked.csv.partial" | wc -l)" -gt 0 ] || fail "D: no tracked rows on disk before its next checkpoint"
    "$ratchet" run --resume "$work/D" >"$work/D.out" 2>&1 || fail "resume D exited $?: $(cat "$work/D.out")"
    for f in series cycles cycle_contacts tracked; do cmp -s "$work/T/$f.csv" "$work/D/$f.csv" || fail "D: $f.csv differs after resume"; done
    exit 0 ;;
  experiment_start_from_stage)
    # Prepare once, stop after compress; cycle from that stage checkpoint in another directory: the same
    # cycles as a run of the whole protocol.
    "$ratchet" run "$scene" -o "$work/A" >/dev/null 2>&1 || fail "run A exited $?"
    "$ratchet" run "$scene" -o "$work/P" --stop-after-stage compress >"$work/P.out" 2>&1 || fail "prepare exited $?"
    [ "$(json_field "$work/P" status)" = '"stopped after stage"' ] || fail "status $(json_field "$work/P" status)"
    [ -s "$work/P/stage-compress.bin" ] || fail "no stage-compress.bin"
    grep -q 'stage cycle' "$work/P.out" && fail "the prepare run cycled"
    "$ratchet" run "$scene" -o "$work/B" --start-from "$work/P/stage-compress.bin" >"$work/B.out" 2>&1 || fail "cycle run exited $?: $(cat "$work/B.out")"
    for f in cycles cycle_contacts tracked; do
      cmp -s <(rows "$work/A/$f.csv") <(rows "$work/B/$f.csv") || fail "$f.csv differs from the whole run's"
    done
    # A stage checkpoint of another sample (scene hash) is refused with one line and exit code 2.
    sed 's/^seed = 1/seed = 2/' "$scene" >"$work/other.toml"
    "$ratchet" run "$work/other.toml" -o "$work/X" --start-from "$work/P/stage-compress.bin" >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] || fail "another sample's checkpoint: exit code not 2"
    [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'another scene' "$work/err.txt" || fail "message: $(cat "$work/err.txt")"
    "$ratchet" run "$scene" -o "$work/Y" --stop-after-stage nosuch >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && grep -q "no stage 'nosuch'" "$work/err.txt" || fail "unknown stage not refused"
    # Refused with one line and exit code 2: no such checkpoint file, a stop after a stage the
    # checkpoint has done already, a checkpoint after the last stage.
    for args in "--start-from $work/nosuch.bin:no such checkpoint" "--start-from $work/P:no such checkpoint" \
      "--start-from $work/P/stage-compress.bin --stop-after-stage settle:already done" \
      "--start-from $work/A/stage-cycle.bin:nothing is left to run" \
      "--resume --start-from $work/P/stage-compress.bin:resume excludes --start-from"; do
      "$ratchet" run "$scene" -o "$work/Z" ${args%%:*} >/dev/null 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q "${args#*:}" "$work/err.txt" ||
        fail "${args%%:*}: exit $rc, $(cat "$work/err.txt")"
      # Refused before writing anything: no run directory is left behind (not even its lock).
      [ ! -e "$work/Z" ] || fail "${args%%:*}: refused, but left $work/Z: $(ls -A "$work/Z" | tr '\n' ' ')"
    done
    # P, stopped after compress, resumed to stop after compress again: nothing runs (sweep restarts its
    # prepare runs so), run.json says so again; resumed to stop after an earlier stage: refused.
    cp "$work/P/checkpoint.bin" "$work/P.bin"
    "$ratchet" run "$scene" -o "$work/P" --resume --stop-after-stage compress >"$work/P2.out" 2>&1 || fail "resume to compress exited $?"
    grep -q "stopped after stage 'compress' already" "$work/P2.out" || fail "resume to compress: $(cat "$work/P2.out")"
    grep -q 'stage relax' "$work/P2.out" && fail "resume to compress ran on"
    [ "$(json_field "$work/P" status)" = '"stopped after stage"' ] || fail "after resume: status $(json_field "$work/P" status)"
    cmp -s "$work/P.bin" "$work/P/checkpoint.bin" || fail "resume to compress changed the checkpoint"
    "$ratchet" run "$scene" -o "$work/P" --resume --stop-after-stage settle >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'already done' "$work/err.txt" || fail "resume to settle: $(cat "$work/err.txt")"
    # Damaged tables or run.json of a stopped run are refused on resume, not continued with a gap.
    "$ratchet" run "$scene" -o "$work/H" --stop-after $(( $(rows "$work/A/cycles.csv" | sed -n 3p | cut -d, -f1) + 10 )) >/dev/null 2>&1 || fail "run H exited $?"
    # H's checkpoint.bin is from inside the cycling stage (its last cycle end): --start-from it would
    # start the stage again from its beginning at a state in its middle. Refused, one line, exit 2.
    "$ratchet" run "$scene" -o "$work/Z2" --start-from "$work/H/checkpoint.bin" >/dev/null 2>"$work/err.txt"
    rc=$?
    [ $rc -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q "steps into stage 'cycle', not at the end of a stage" "$work/err.txt" ||
      fail "--start-from a mid-stage checkpoint: exit $rc, $(cat "$work/err.txt")"
    for f in series cycles; do
      cp -r "$work/H" "$work/H_$f"
      sed -i '$d' "$work/H_$f/$f.csv.partial"  # the last row of the checkpoint's
      "$ratchet" run "$scene" -o "$work/H_$f" --resume >/dev/null 2>"$work/err.txt"
      [ $? -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q "$f.csv.partial: .*cannot resume" "$work/err.txt" ||
        fail "$f.csv with a row cut: $(cat "$work/err.txt")"
    done
    cp -r "$work/H" "$work/H_json" && truncate -s 200 "$work/H_json/run.json"
    "$ratchet" run "$scene" -o "$work/H_json" --resume >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && grep -q 'run.json: damaged' "$work/err.txt" || fail "cut run.json: $(cat "$work/err.txt")"
    : >"$work/H_json/checkpoint.bin" && cp "$work/H/run.json" "$work/H_json/run.json"
    "$ratchet" run "$scene" -o "$work/H_json" --resume >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && grep -q 'checkpoint.bin: empty: damaged' "$work/err.txt" || fail "empty checkpoint: $(cat "$work/err.txt")"
    "$ratchet" run "$scene" -o "$work/H" --resume >/dev/null 2>&1 || fail "undamaged H does not resume"
    # A run started with --cycles resumes from its directory alone (run.json keeps the --cycles).
    "$ratchet" run "$scene" -o "$work/Q" --cycles 2 --stop-after $(( $(rows "$work/A/cycles.csv" | sed -n 2p | cut -d, -f1) + 10 )) >/dev/null 2>&1 || fail "run Q exited $?"
    "$ratchet" run --resume "$work/Q" >"$work/Q.out" 2>&1 || fail "resume Q from its directory: $(cat "$work/Q.out")"
    [ "$(rows "$work/Q/cycles.csv" | wc -l)" -eq 3 ] || fail "Q: not 3 rows in cycles.csv (N = 0..2)"
    # A run stopped by an error that is not numerical (here: too few grains for the strain set, a
    # scene value the packing does not allow: exit 2, naming the file and the keys) says so in
    # run.json, and on one line.
    sed 's/^strain_radius = 3.0$/strain_radius = 3.0\nmin_contacts = 100/' "$scene" >"$work/nostrain.toml"
    "$ratchet" run "$work/nostrain.toml" -o "$work/N" >/dev/null 2>"$work/err.txt"
    rc=$?
    [ $rc -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] &&
      grep -q "^ratchet: $work/nostrain.toml: cannot measure strain .*measure.strain_radius = 3, min_contacts = 100" "$work/err.txt" ||
      fail "strain set error: exit $rc, $(cat "$work/err.txt")"
    json_field "$work/N" status | grep -q '^"failed: .*cannot measure strain' || fail "run.json status $(json_field "$work/N" status)"
    exit 0 ;;
  sweep_rates_and_restart)
    "$ratchet" sweep "$scene" --seeds 1,2 --amplitudes 0.01,0.6 --cycles 2 -o "$work/S" --jobs 2 >"$work/out.txt" 2>&1 ||
      fail "sweep exited $?: $(tail -3 "$work/out.txt")"
    for s in 1 2; do
      [ "$(json_field "$work/S/seed-$s/prepare" status)" = '"stopped after stage"' ] || fail "seed $s: not prepared"
      for a in 0.01 0.6; do
        [ "$(json_field "$work/S/seed-$s/amp-$a" status)" = '"completed"' ] || fail "seed $s amp $a: not completed"
        [ "$(rows "$work/S/seed-$s/amp-$a/cycles.csv" | wc -l)" -eq 3 ] || fail "seed $s amp $a: not 3 rows (N = 0..2)"
      done
    done
    # Both amplitudes of a seed start from the same prepared sample: the same Φ0.
    for s in 1 2; do
      [ "$(rows "$work/S/seed-$s/amp-0.01/cycles.csv" | head -1 | cut -d, -f1,8)" = \
        "$(rows "$work/S/seed-$s/amp-0.6/cycles.csv" | head -1 | cut -d, -f1,8)" ] || fail "seed $s: amplitudes start from different states"
    done
    grep -Eq '^0\.6 +2 +2 ' "$work/out.txt" || fail "no rate row for 0.6: $(cat "$work/out.txt")"
    [ "$(rows "$work/S/rates.csv" | wc -l)" -eq 4 ] || fail "rates.csv does not have 4 rows"
    [ "$(rows "$work/S/rates.csv" | grep -c ',completed$')" -eq 4 ] || fail "rates.csv: not every run completed: $(rows "$work/S/rates.csv")"
    # A seed whose sample packed back into its tessellation (Phi_0 > 0.99) is named under the table, and only such.
    for s in 1 2; do
      tiled=$(rows "$work/S/rates.csv" | awk -F, -v s=$s '$2==s && $6>0.99 {t=1} END {print t+0}')
      named=$(grep -c "^(seed $s: Phi_0 above 0.99" "$work/out.txt")
      [ "$tiled" -eq "$named" ] || fail "seed $s: Phi_0 > 0.99 is $tiled, named $named times"
    done
    # The rate is the slope of gamma_N over the second half of the cycles: with 2 cycles, gamma_2 - gamma_1.
    want=$(rows "$work/S/seed-1/amp-0.6/cycles.csv" | awk -F, '$2==1 {g1=$5} $2==2 {g2=$5} END {printf "%.6e", g2-g1}')
    got=$(rows "$work/S/rates.csv" | awk -F, '$1=="0.6" && $2==1 {printf "%.6e", $4}')
    [ "$want" = "$got" ] || fail "rate $got, expected gamma_2 - gamma_1 = $want"
    # Started again: nothing to run; an interrupted run is resumed, not restarted.
    "$ratchet" sweep "$scene" --seeds 1,2 --amplitudes 0.01,0.6 --cycles 2 -o "$work/S" >"$work/again.txt" 2>&1 || fail "second sweep exited $?"
    grep -q '(6 runs, 6 already complete)' "$work/again.txt" || fail "completed runs were not skipped: $(head -1 "$work/again.txt")"
    # Started again with another cycle count: refused (exit 2, one line), and the runs' scene files
    # still say what their results were computed with.
    cp "$work/S/seed-1/amp-0.6/scene.toml" "$work/scene-before.toml"
    "$ratchet" sweep "$scene" --seeds 1,2 --amplitudes 0.01,0.6 --cycles 3 -o "$work/S" >"$work/out3.txt" 2>"$work/err3.txt"
    rc=$?
    [ $rc -eq 2 ] && [ "$(wc -l <"$work/err3.txt")" -eq 1 ] && grep -q 'holds a run of another scene' "$work/err3.txt" ||
      fail "another --cycles: exit $rc, $(cat "$work/err3.txt")"
    cmp -s "$work/scene-before.toml" "$work/S/seed-1/amp-0.6/scene.toml" || fail "another --cycles rewrote a run's scene.toml"
    # A seed or amplitude given twice is refused; amplitudes that print alike under %g do not share a directory.
    for args in "--seeds 1,1 --amplitudes 0.6" "--seeds 1 --amplitudes 0.6,0.6"; do
      "$ratchet" sweep "$scene" $args --cycles 2 -o "$work/S" >/dev/null 2>"$work/err4.txt"
      [ $? -eq 2 ] && grep -q 'is given twice' "$work/err4.txt" || fail "$args: $(cat "$work/err4.txt")"
    done
    # A seed beyond the range is refused, not clamped to another sample's.
    "$ratchet" sweep "$scene" --seeds 99999999999999999999 --amplitudes 0.6 --cycles 2 -o "$work/S" >/dev/null 2>"$work/err4.txt"
    [ $? -eq 2 ] && grep -q 'a seed is a whole number from 0 to' "$work/err4.txt" || fail "a huge seed: $(cat "$work/err4.txt")"
    # An empty item of a list is refused, not dropped (1,,2 ran two seeds).
    for args in "--seeds 1,,2 --amplitudes 0.6:an empty seed" "--seeds 1 --amplitudes 0.6,:an empty amplitude"; do
      "$ratchet" sweep "$scene" ${args%%:*} --cycles 2 -o "$work/S" >/dev/null 2>"$work/err4.txt"
      [ $? -eq 2 ] && grep -q "${args#*:}" "$work/err4.txt" || fail "${args%%:*}: $(cat "$work/err4.txt")"
    done
    "$ratchet" sweep "$scene" --seeds 1 --amplitudes 0.6,0.6000001 --cycles 1 -o "$work/T" >"$work/out5.txt" 2>&1 ||
      fail "close amplitudes: exit $?: $(tail -3 "$work/out5.txt")"
    [ -d "$work/T/seed-1/amp-0.6000001" ] && [ ! -d "$work/T/seed-1/amp-0.6/backup-1" ] || fail "0.6 and 0.6000001 share a directory"
    # SIGTERM to a sweep stops its runs too (none is left writing), exit 143; started again, it goes on.
    sed -e 's/^hold = 2000.0 .*/hold = 200000.0/' -e 's/^max_duration = 50000.0/max_duration = 500000.0/' "$scene" >"$work/slow.toml"
    "$ratchet" sweep "$work/slow.toml" --seeds 1 --amplitudes 0.6 --cycles 2 -o "$work/W" >"$work/w.out" 2>"$work/w.err" &
    sweep=$!
    for _ in $(seq 1 100); do [ -s "$work/W/seed-1/prepare/run.json" ] && break; sleep 0.1; done
    # (The runs are looked for in /proc, not with pgrep: procps is not on every Debian machine, and a
    # missing pgrep would let the check below pass without looking.)
    running "run $work/W/" || fail "no run of the sweep found while it goes"
    kill -TERM $sweep
    wait $sweep
    rc=$?
    [ $rc -eq 143 ] && grep -q 'stopped by SIGTERM' "$work/w.err" || fail "sweep on SIGTERM: exit $rc, $(cat "$work/w.err")"
    sleep 0.2
    running "run $work/W/" && fail "a run of the stopped sweep is still going"
    # kill -9 of the sweep: its runs end with it (they are told when their parent goes).
    "$ratchet" sweep "$work/slow.toml" --seeds 1 --amplitudes 0.6 --cycles 2 -o "$work/W9" >/dev/null 2>&1 &
    sweep=$!
    for _ in $(seq 1 100); do [ -s "$work/W9/seed-1/prepare/run.json" ] && break; sleep 0.1; done
    running "run $work/W9/" || fail "no run of the second sweep found while it goes"
    kill -KILL $sweep
    wait $sweep 2>/dev/null
    for _ in $(seq 1 50); do running "run $work/W9/" || break; sleep 0.1; done
    running "run $work/W9/" && fail "a run of the sweep killed with -9 is still going"
    # One sample has no standard deviation: "(n = 1)", not "+- 0".
    "$ratchet" sweep "$scene" --seeds 1 --amplitudes 0.6 --cycles 2 -o "$work/U" >"$work/u.out" 2>&1 || fail "one-seed sweep exited $?"
    grep -Eq '^0\.6 +1 +2 +[0-9.e+-]+ \(n = 1\)' "$work/u.out" || fail "one-seed table: $(grep '^0.6' "$work/u.out")"
    # One cycle: the runs are samples, without a rate, and the table says why.
    grep -Eq '^0\.6000001 +1 +1 +- ' "$work/out5.txt" && grep -q 'a run of one cycle has no rate' "$work/out5.txt" ||
      fail "one-cycle table: $(cat "$work/out5.txt")"
    exit 0 ;;
  figures_from_run_and_sweep)
    "$ratchet" run "$scene" -o "$work/A" >/dev/null 2>&1 || fail "run exited $?"
    "$ratchet" figures "$work/A" >"$work/out.txt" 2>&1 || fail "figures exited $?: $(cat "$work/out.txt")"
    for f in fig1a fig1b fig1c fig1d fig3a fig3b fig3c fig3d fig4 fig5; do
      [ "$(head -c 8 "$work/A/figures/$f.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$f.png is not a PNG"
      [ "$(grep -vc '^#' "$work/A/figures/$f.csv")" -gt 2 ] || fail "$f.csv holds no data"
    done
    # Fig. 1b's CSV is cycles.csv's (N, gamma): the figure shows the run's data.
    [ "$(grep -v '^#' "$work/A/figures/fig1b.csv" | awk -F, '$1=="γ_N" {print $2 "," $3}')" = \
      "$(rows "$work/A/cycles.csv" | cut -d, -f2,5)" ] || fail "fig1b.csv is not the run's gamma_N"
    # Fig. 3b-d are of one cycle, by default the last the tracked contacts cover (3 here), with the
    # five dots at 0, 0.5 t0, ..., 2 t0 into it; --loop-cycle picks another; one past them is refused.
    head -1 "$work/A/figures/fig3b.csv" | grep -q '^# Fig. 3b: force loop of contact [0-9]*:[0-9]* in cycle 3, ' ||
      fail "fig3b is not of cycle 3: $(head -1 "$work/A/figures/fig3b.csv")"
    [ "$(grep -c '^"t = 0, 0.5 t0, …, 2 t0 into cycle 3",' "$work/A/figures/fig3b.csv")" -eq 5 ] || fail "fig3b: not 5 dots"
    "$ratchet" figures "$work/A" --loop-cycle 1 >/dev/null 2>&1 || fail "--loop-cycle 1 exited $?"
    head -1 "$work/A/figures/fig3c.csv" | grep -q ' in cycle 1, ' || fail "--loop-cycle 1: $(head -1 "$work/A/figures/fig3c.csv")"
    "$ratchet" figures "$work/A" --loop-cycle 4 >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'cover 3 cycles' "$work/err.txt" ||
      fail "--loop-cycle 4: $(cat "$work/err.txt")"
    # Fig. 5 follows n_s through the cycles: every series.csv row of the cycling stage, then a mean per cycle.
    [ "$(grep -c '^n_s (series.csv),' "$work/A/figures/fig5.csv")" -eq "$(rows "$work/A/series.csv" | grep -c ',cycle,')" ] ||
      fail "fig5: not every cycling row of series.csv"
    [ "$(grep -c '^"mean over cycle N, at N - 1/2",' "$work/A/figures/fig5.csv")" -eq 3 ] || fail "fig5: not 3 cycle means"
    "$ratchet" sweep "$scene" --seeds 1,2 --amplitudes 0,0.01,0.6 --cycles 2 -o "$work/S" >/dev/null 2>&1 || fail "sweep exited $?"
    "$ratchet" figures "$work/S" >"$work/out.txt" 2>&1 || fail "sweep figures exited $?: $(cat "$work/out.txt")"
    for f in fig2 fig1b fig5; do [ -s "$work/S/figures/$f.png" ] && [ -s "$work/S/figures/$f.csv" ] || fail "sweep: no $f"; done
    # Fig. 2: a marker per loaded run, and each sample's unloaded control (rate > 0) as a line at its rate.
    awk -F, '$1 == 0 && $4 > 0 {print "reference: sample " $2 " unloaded (creep),," $4 ",horizontal"}' \
      <(grep -v '^#' "$work/S/rates.csv" | tail -n +2) | sort >"$work/want.txt"
    grep '^reference: sample' "$work/S/figures/fig2.csv" | sort >"$work/got.txt"
    [ -s "$work/want.txt" ] && cmp -s "$work/want.txt" "$work/got.txt" || fail "fig2: the unloaded controls are not lines at their rates"
    # A sample whose grains fitted back into their tessellation (phi_0 > 0.99) says so in fig2's legend.
    want=$(grep -v '^#' "$work/S/rates.csv" | awk -F, 'NR > 1 && $6 > 0.99 && $1 > 0 {print "sample " $2 " (Φ0 = "}' | sort -u)
    got=$(grep -v '^#' "$work/S/figures/fig2.csv" | grep -o '^"\?sample [0-9]* (Φ0 = ' | tr -d '"' | sort -u)
    [ "$want" = "$got" ] || fail "fig2: tiled samples in the legend: $got, want $want"
    "$ratchet" figures "$work/nosuch" >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "a missing directory: not exit 2 with one line"
    # A run that did not reach cycling: no empty figures, no NaN readings, each figure skipped with why.
    "$ratchet" run "$scene" -o "$work/P" --stop-after-stage settle >/dev/null 2>&1 || fail "run P exited $?"
    "$ratchet" figures "$work/P" >"$work/out.txt" 2>&1 || fail "figures of P exited $?: $(cat "$work/out.txt")"
    grep -qi 'nan' "$work/out.txt" && fail "figures of P printed NaN: $(cat "$work/out.txt")"
    grep -q '^wrote 0 figures' "$work/out.txt" && grep -q 'skipped fig1b, fig1d, fig5: cycles.csv has no rows' "$work/out.txt" &&
      grep -q 'skipped fig3a: cycle_contacts.csv has no contacts at N = 0' "$work/out.txt" || fail "figures of P: $(cat "$work/out.txt")"
    # A failed run: figures say so.
    sed -i 's/^  "status": "stopped after stage",$/  "status": "failed: step 9 (a test)",/' "$work/P/run.json"
    "$ratchet" figures "$work/P" >/dev/null 2>"$work/err.txt" || fail "figures of a failed run exited $?"
    grep -q 'figures: warning: .*: the run failed (run.json: failed: step 9 (a test))' "$work/err.txt" ||
      fail "figures of a failed run: $(cat "$work/err.txt")"
    exit 0 ;;
  render_sequence)
    "$ratchet" run "$scene" -o "$work/A" >/dev/null 2>&1 || fail "run exited $?"
    "$ratchet" render "$work/A" --fill stress >"$work/out.txt" 2>&1 || fail "render exited $?: $(cat "$work/out.txt")"
    # One frame per cycle end, N = 0..3, each a 1280 × 960 PNG.
    [ "$(ls "$work/A/frames" | grep -c '^frame_.*\.png$')" -eq 4 ] || fail "not 4 frames: $(ls "$work/A/frames")"
    [ "$(od -An -tx1 -j16 -N8 "$work/A/frames/frame_000003.png" | tr -d ' \n')" = 00000500000003c0 ] || fail "frame is not 1280 x 960"
    # The same run rendered twice: byte-identical frames.
    "$ratchet" render "$work/A" --fill stress -o "$work/again" >/dev/null 2>&1 || fail "second render exited $?"
    cmp -s "$work/A/frames/frame_000002.png" "$work/again/frame_000002.png" || fail "frames differ between two renders"
    # Fewer layers, a smaller file (less ink); an unknown layer is refused.
    "$ratchet" render "$work/A" --layers grains -o "$work/plain" >/dev/null 2>&1 || fail "plain render exited $?"
    [ "$(stat -c %s "$work/plain/frame_000002.png")" -lt "$(stat -c %s "$work/A/frames/frame_000002.png")" ] || fail "grains only is not smaller"
    "$ratchet" render "$work/A" --layers grains,bogus >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && grep -q 'unknown layer "bogus"' "$work/err.txt" || fail "bad layer: $(cat "$work/err.txt")"
    # The strain set's outlines, from run.json's ids: grains plus the strain layer is another picture.
    grep -Eq '"strain_set": \{"grains": [1-9][0-9]*, "rattlers_left_out": [0-9]+, "ids": \[[0-9]' "$work/A/run.json" ||
      fail "run.json has no strain set ids"
    "$ratchet" render "$work/A" --layers grains,strain -o "$work/strain" >/dev/null 2>&1 || fail "strain render exited $?"
    ! cmp -s "$work/plain/frame_000002.png" "$work/strain/frame_000002.png" || fail "the strain layer draws nothing"
    # A damaged table is refused with its file and line, not read as other numbers.
    sed '5s/,[^,]*$/,12abc/' "$work/A/cycle_grains.csv" >"$work/bad.csv" && cp -r "$work/A" "$work/D" && mv "$work/bad.csv" "$work/D/cycle_grains.csv"
    "$ratchet" render "$work/D" -o "$work/damaged" >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'cycle_grains.csv:5: column .* is "12abc", not a number' "$work/err.txt" ||
      fail "damaged table: $(cat "$work/err.txt")"
    # --mp4 without ffmpeg on PATH: exit 1 and one line saying it is not installed, the frames kept.
    mkdir -p "$work/nopath"
    PATH=$work/nopath "$ratchet" render "$work/A" --mp4 -o "$work/nompeg" >"$work/out.txt" 2>"$work/err.txt"; rc=$?
    [ $rc -eq 1 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'ffmpeg is not installed' "$work/err.txt" ||
      fail "--mp4 without ffmpeg: exit $rc, $(cat "$work/err.txt")"
    [ -s "$work/nompeg/frame_000000.png" ] || fail "--mp4 without ffmpeg: frames lost"
    # With ffmpeg (scripts/setup.sh test installs it): an H.264 video of every frame, at the frames' size.
    command -v ffprobe >/dev/null || fail "ffmpeg is not installed (scripts/setup.sh test installs it)"
    "$ratchet" render "$work/A" --mp4 >"$work/out.txt" 2>"$work/err.txt" || fail "--mp4 with ffmpeg: exit $?, $(cat "$work/err.txt")"
    frames=$(find "$work/A/frames" -name 'frame_*.png' | wc -l)
    [ "$(ffprobe -v error -count_frames -show_entries stream=codec_name,width,height,nb_read_frames -of csv=p=0 "$work/A/frames.mp4")" = \
      "h264,1280,960,$frames" ] || fail "frames.mp4 is not $frames H.264 frames of 1280 x 960"
    # A scene's states.csv and contacts.csv as the source.
    "$ratchet" run "$src/assets/scenes/lattice.toml" -o "$work/L" >/dev/null 2>&1 || fail "lattice run exited $?"
    "$ratchet" render "$work/L" --every 10 >"$work/out.txt" 2>&1 || fail "states render exited $?: $(cat "$work/out.txt")"
    grep -q 'one per recorded step' "$work/out.txt" || fail "states source not used"
    # One colour scale for the sequence, fitted to the rotations (a few 0.01 rad over 3 cycles), not to
    # the fallback [0, 1] of frame N = 0, whose rotations are all 0; one force scale, printed.
    "$ratchet" render "$work/A" --fill rotation -o "$work/rot" >"$work/out.txt" 2>&1 || fail "rotation render exited $?"
    top=$(sed -n 's/.*colour scale of the rotation fill: .* to \([^ ]*\) .*/\1/p' "$work/out.txt")
    awk -v t="$top" 'BEGIN { exit !(t > 0 && t < 0.5) }' || fail "rotation colour scale up to '$top': $(cat "$work/out.txt")"
    grep -q 'force chains 0.1 l wide at |f_n| = ' "$work/out.txt" || fail "no force scale: $(cat "$work/out.txt")"
    # The paper's gain on this small, fast sample draws arrows across the box: said, with a gain that fits.
    grep -q 'ratchet arrows up to .* --gain .* keeps them under' "$work/out.txt" || fail "no long-arrow warning"
    # Frames go to OUT.partial first and replace OUT's only when all are written; a stale OUT.partial is
    # cleared, and none is left.
    mkdir -p "$work/rot.partial" && touch "$work/rot.partial/frame_000099.png"
    "$ratchet" render "$work/A" --fill rotation -o "$work/rot" >/dev/null 2>&1 || fail "second rotation render exited $?"
    [ ! -e "$work/rot.partial" ] || fail "rot.partial left behind"
    [ "$(ls "$work/rot")" = "$(printf 'frame_00000%d.png\n' 0 1 2 3)" ] || fail "rot/ holds $(ls "$work/rot" | tr '\n' ' ')"
    exit 0 ;;
  inspect_contacts)
    "$ratchet" run "$scene" -o "$work/A" >/dev/null 2>&1 || fail "run exited $?"
    "$ratchet" inspect "$work/A" --top 2 >"$work/out.txt" 2>&1 || fail "inspect exited $?: $(cat "$work/out.txt")"
    [ "$(grep -c '^Contact [0-9]*:[0-9]*, followed from' "$work/out.txt")" -eq 2 ] || fail "not two summaries: $(cat "$work/out.txt")"
    grep -q ' l per cycle' "$work/out.txt" || fail "no net slip per cycle"
    # The first summary is the contact with the largest |net slip| per cycle, and its net slip is the
    # sum of the changes of xi in tracked.csv between its samples, but for those across a break
    # (formed = 1).
    pair=$(sed -n 's/^Contact \([0-9]*\):\([0-9]*\),.*/\1 \2/p' "$work/out.txt" | head -1)
    set -- $pair
    want=$(rows "$work/A/tracked.csv" | awk -F, -v i="$1" -v j="$2" '$5==i && $6==j {if (n++ && $14==0) s+=$12-p; p=$12} END {printf "%.3e", s}')
    grep -q "Its net plastic slip is $want l" "$work/out.txt" || fail "net slip is not $want: $(head -1 "$work/out.txt")"
    for f in loop xi; do
      [ -s "$work/A/inspect/contact-$1-$2-$f.png" ] && [ -s "$work/A/inspect/contact-$1-$2-$f.csv" ] || fail "no $f plot"
    done
    "$ratchet" inspect "$work/A" --contact "$2:$1" >/dev/null 2>&1 || fail "--contact J:I of a tracked pair failed"
    "$ratchet" inspect "$work/A" --contact 0:63 >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'not tracked' "$work/err.txt" || fail "untracked contact: $(cat "$work/err.txt")"
    "$ratchet" inspect "$work/A" --contact 1:2 --top 1 >/dev/null 2>&1; [ $? -eq 2 ] || fail "both --contact and --top accepted"
    "$ratchet" inspect "$work/A" --contact "$1:$2abc" >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && grep -q 'is not I:J' "$work/err.txt" || fail "--contact with trailing text: $(cat "$work/err.txt")"
    "$ratchet" inspect "$work/A" --top 99 >"$work/out.txt" 2>&1 || fail "--top 99 exited $?"
    grep -q '^(--top 99: the run tracked [0-9]* contacts*, all shown)' "$work/out.txt" || fail "--top beyond the tracked: $(head -1 "$work/out.txt")"
    # A run stopped before cycling has tracked nothing: one line, exit 2, no inspect/ left behind.
    "$ratchet" run "$scene" -o "$work/P" --stop-after-stage compress >/dev/null 2>&1 || fail "prepare exited $?"
    "$ratchet" inspect "$work/P" --top 1 >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && grep -q 'tracked.csv has no samples' "$work/err.txt" && [ ! -e "$work/P/inspect" ] || fail "no tracked samples: $(cat "$work/err.txt")"
    exit 0 ;;
  run_writes_frames)
    # paper_small.toml with frames (its [output] table is last, so appended keys go into it): a frame every
    # 5000 steps and 4 a cycle (every 1000 steps while cycling), 320 x 240, filled by stress.
    cp "$scene" "$work/frames.toml"
    printf 'frames_every = 5000\nframes_per_cycle = 4\nframes_size = [320, 240]\nframes_fill = "stress"\n' >>"$work/frames.toml"
    "$ratchet" run "$scene" -o "$work/A" >/dev/null 2>&1 || fail "run without frames exited $?"
    "$ratchet" run "$work/frames.toml" -o "$work/F" >"$work/F.out" 2>&1 || fail "run with frames exited $?: $(cat "$work/F.out")"
    # The frames expected: every multiple of 5000 up to the last step, and the cycling stage's start + 1000 k,
    # k = 0..12 (4 a cycle, 3 cycles, and the end of the last), one frame per step, numbered in step order.
    start=$(rows "$work/A/cycles.csv" | head -1 | cut -d, -f1)
    end=$(json_field "$work/A" steps_done)
    awk -v s="$start" -v e="$end" 'BEGIN { for (k = 0; k <= e; k += 5000) print k; for (k = 0; k <= 12; k++) print s + 1000 * k }' |
      sort -n | uniq >"$work/want_steps.txt"
    rows "$work/F/frames.csv" | cut -d, -f1 >"$work/got_steps.txt"
    cmp -s "$work/want_steps.txt" "$work/got_steps.txt" || fail "frames.csv steps: $(tr '\n' ' ' <"$work/got_steps.txt"), expected $(tr '\n' ' ' <"$work/want_steps.txt")"
    n=$(wc -l <"$work/want_steps.txt")
    [ "$(rows "$work/F/frames.csv" | cut -d, -f2 | tr '\n' ' ')" = "$(seq -s ' ' 0 $((n - 1))) " ] || fail "frames.csv numbers are not 0..$((n - 1))"
    [ "$(ls "$work/F/frames" | grep -c '^frame_[0-9]*\.png$')" -eq "$n" ] || fail "not $n frames: $(ls "$work/F/frames" | tr '\n' ' ')"
    # Each row ends with its frame's bounds (the walls here); the first row's, the loose sample's box,
    # holds the compressed sample's of the last row (the view every frame is drawn in).
    rows "$work/F/frames.csv" | awk -F, 'NF != 13 { print "row of " NF " fields: " $0; exit 1 }
      NR == 1 { x0 = $10; y0 = $11; x1 = $12; y1 = $13 } END { if (!($10 >= x0 && $11 >= y0 && $12 < x1 && $13 < y1 &&
      ($12 - $10) < 0.9 * (x1 - x0))) { print "first " x0 " " y0 " " x1 " " y1 ", last " $10 " " $11 " " $12 " " $13; exit 1 } }' ||
      fail "frames.csv bounds"
    [ "$(ls "$work/F/frames" | grep -vc '^frame_[0-9]*\.png$')" -eq 0 ] || fail "other files in frames/: $(ls "$work/F/frames")"
    for f in "$work/F/frames/"frame_*.png; do
      [ "$(od -An -tx1 -N8 "$f" | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$f is not a PNG"
      [ "$(od -An -tx1 -j12 -N12 "$f" | tr -d ' \n')" = 4948445200000140000000f0 ] || fail "$f: IHDR is not 320 x 240"
    done
    # The last cycle's end: the cycling stage, cycle 3, t/t0 = 6.
    rows "$work/F/frames.csv" | awk -F, -v s="$start" '$1 == s + 12000 { exit !($4 == "cycle" && $5 == 3 && $6 == 6) }' ||
      fail "the last cycle's frame: $(rows "$work/F/frames.csv" | grep "^$((start + 12000)),")"
    # The run's other outputs are the same with and without frames.
    for f in series.csv cycles.csv cycle_contacts.csv cycle_grains.csv tracked.csv checkpoint.bin; do
      cmp -s "$work/A/$f" "$work/F/$f" || fail "$f differs with frames"
    done
    [ "$(json_field "$work/A" state_hash)" = "$(json_field "$work/F" state_hash)" ] || fail "state hash differs with frames"
    # Stopped half-way through cycle 2 (as if killed: frames past the checkpoint written, a stray temporary),
    # then resumed: the same frames, byte for byte, and the same frames.csv.
    "$ratchet" run "$work/frames.toml" -o "$work/B" --stop-after $((start + 4000 + 2500)) >/dev/null 2>&1 || fail "run B exited $?"
    touch "$work/B/frames/frame_000099.png" "$work/B/frames/frame_000003.png.tmp.1.2"
    "$ratchet" run --resume "$work/frames.toml" -o "$work/B" >"$work/B.out" 2>&1 || fail "resume B exited $?: $(cat "$work/B.out")"
    # Killed for real (kill -9) once a few frames are out, then resumed.
    "$ratchet" run "$work/frames.toml" -o "$work/K" >/dev/null 2>&1 &
    pid=$!
    for _ in $(seq 1 600); do [ -e "$work/K/frames/frame_000010.png" ] && break; sleep 0.05; done
    kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
    "$ratchet" run --resume "$work/frames.toml" -o "$work/K" >"$work/K.out" 2>&1 || fail "resume K exited $?: $(cat "$work/K.out")"
    for r in B K; do
      [ "$(ls "$work/F/frames")" = "$(ls "$work/$r/frames")" ] || fail "$r: another frame set after resume: $(ls "$work/$r/frames" | tr '\n' ' ')"
      for f in "$work/F/frames/"*.png; do cmp -s "$f" "$work/$r/frames/${f##*/}" || fail "$r: ${f##*/} differs after resume"; done
      cmp -s "$work/F/frames.csv" "$work/$r/frames.csv" || fail "$r: frames.csv differs after resume"
      cmp -s "$work/F/cycles.csv" "$work/$r/cycles.csv" || fail "$r: cycles.csv differs after resume"
    done
    # `ratchet render` never replaces the frames `ratchet run` wrote (frames.csv lists them): exit 2, one line.
    n_before=$(ls "$work/F/frames" | wc -l)
    "$ratchet" render "$work/F" >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q 'holds the frames `ratchet run` wrote' "$work/err.txt" ||
      fail "render over the run's frames: $(cat "$work/err.txt")"
    [ "$(ls "$work/F/frames" | wc -l)" -eq "$n_before" ] || fail "render removed the run's frames"
    # From states.csv (F records none: a copy that does) the strain set of run.json.
    cp "$work/frames.toml" "$work/states.toml" && printf 'states_every = 5000\n' >>"$work/states.toml"
    "$ratchet" run "$work/states.toml" -o "$work/S" >/dev/null 2>&1 || fail "states run exited $?"
    "$ratchet" render "$work/S" --source states --layers grains -o "$work/s_plain" >/dev/null 2>&1 || fail "states render exited $?"
    "$ratchet" render "$work/S" --source states --layers grains,strain -o "$work/s_strain" >/dev/null 2>&1 || fail "states strain render exited $?"
    ! cmp -s "$work/s_plain/frame_000002.png" "$work/s_strain/frame_000002.png" || fail "states frames: the strain layer draws nothing"
    # Bad values: exit 2, one line at file:line:column.
    line=$(($(wc -l <"$scene") + 1))
    bad() {  # NAME SCENE_TEXT_FILE EXPECTED_MESSAGE_PART
      "$ratchet" run "$2" -o "$work/bad_$1" >/dev/null 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] || fail "$1: exit $rc, expected 2"
      [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q -- "$3" "$work/err.txt" || fail "$1: $(cat "$work/err.txt")"
    }
    { cat "$scene"; echo 'frames_every = -1'; } >"$work/neg.toml"
    bad negative "$work/neg.toml" "neg.toml:$line:16: output.frames_every: must be ≥ 0, got -1"
    { cat "$scene"; echo 'frames_every = 100'; echo 'frames_layers = ["grains", "bogus"]'; } >"$work/layer.toml"
    bad layer "$work/layer.toml" "layer.toml:$((line + 1)):28: output.frames_layers\[1\]: unknown layer \"bogus\""
    printf '[[grains.polygon]]\nvertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]\nposition = [0.0, 0.5]\n[run]\nsteps = 10\n[output]\nframes_per_cycle = 10\n' >"$work/noprot.toml"
    bad no_protocol "$work/noprot.toml" "noprot.toml:7:20: output.frames_per_cycle: needs a \[protocol\]"
    exit 0 ;;
  *) fail "unknown check $check" ;;
esac
