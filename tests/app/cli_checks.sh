#!/usr/bin/env bash
# One check of the `ratchet` command line per call: cli_checks.sh CHECK RATCHET WORKDIR [SOURCE_DIR]
set -u
check=$1 ratchet=$2 work=$3 src=${4:-}
scenes=$src/assets/scenes
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
# One line on stderr (file $1), for command $2.
one_line() { [ "$(wc -l <"$1")" -eq 1 ] || fail "$2 printed $(wc -l <"$1") lines on stderr, expected 1: $(cat "$1")"; }
# The value of a one-line field of run.json: json_field DIR KEY
json_field() { sed -n "s/^  \"$2\": \(.*\),\$/\1/p" "$1/run.json"; }
# No temporary or working file left in a run directory.
no_leftovers() { [ -z "$(find "$1" -name '*.tmp.*' -o -name '*.partial')" ] || fail "$1: temporary file left behind"; }
# The same CSVs and the same final state in two run directories.
same_run() {
  for f in states.csv contacts.csv; do
    [ -e "$1/$f" ] || [ -e "$2/$f" ] || continue
    cmp -s "$1/$f" "$2/$f" || fail "$f differs between $1 and $2"
  done
  [ -n "$(json_field "$1" state_hash)" ] && [ "$(json_field "$1" state_hash)" = "$(json_field "$2" state_hash)" ] ||
    fail "state hash differs between $1 and $2"
}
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
    # The columns line up whatever the bytes of "±" (two in UTF-8): the paper's figure in one column.
    [ "$(grep 'area std dev' "$work/out.txt" | grep -o '  0.245 ± 0.015' | wc -l)" -eq 1 ] || fail "columns run together: $(grep 'area std dev' "$work/out.txt")"
    # No bulk cell (every cell of a 2 x 1 lattice is clipped): n/a and null, not 0.
    "$ratchet" sample --nx 2 --ny 1 -o "$work/r" >"$work/out.txt" || fail "2 x 1 sample exited $?"
    grep -q 'mean edges, bulk cells *n/a' "$work/out.txt" || fail "bulk edges of no bulk cell: $(grep bulk "$work/out.txt")"
    grep -q '"mean_edges_bulk": null' "$work/r/sample.json" || fail "sample.json: $(grep bulk "$work/r/sample.json")"
    # The units line says the sample's extent with its lattice side.
    "$ratchet" sample --cell 2 -o "$work/c" >/dev/null || fail "cell 2 sample exited $?"
    grep -q '^# units: .*the lattice side is 2 l, so the sample is \[0, 40\] x \[0, 40\]$' "$work/c/polygons.csv" || fail "units line: $(sed -n 2p "$work/c/polygons.csv")"
    exit 0 ;;
  bad_usage_exits_2)
    for args in "sample --nx 0" "sample --bogus" "frobnicate" "bench" "sample --nx abc" "bench contacts --pairs 1" \
                "run" "run --threads 0 s.toml" "run --checkpoint-every 0 s.toml" "run --bogus s.toml" "run nosuch.toml" \
                "sweep nosuch.toml" "sweep --jobs 0 s.toml" "sweep --seeds x s.toml" "render" "render $work/nosuch" \
                "figures" "figures $work/nosuch" "inspect" "inspect $work/nosuch --top 2" "inspect $work" "serve" \
                "serve $work/nosuch" "serve --port 70000 s.toml" "bench step --steps 1" "bench render --frames 0" \
                "bench accuracy" "bench accuracy nosuch.toml" "sample --seeds 0" "sample --seed -1" \
                "sample --seed 18446744073709551615 --seeds 2" "sample --seed 18446744073709551616" "bench bogus" "run /dev/zero" "sweep /dev/zero" \
                "render $work --fps 5" "serve s.toml --host="; do
      # shellcheck disable=SC2086
      "$ratchet" $args >"$work/out.txt" 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] || fail "'ratchet $args' exited $rc, expected 2"
      [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "'ratchet $args' printed $(wc -l <"$work/err.txt") error lines, expected 1"
    done
    # One run at a time in a directory: a second one is refused while the first goes on, and can go
    # once it has ended.
    sed 's/^duration = .*/duration = 1e6/' "$scenes/column.toml" >"$work/long.toml"
    "$ratchet" run "$work/long.toml" -o "$work/busy" >/dev/null 2>&1 &
    first=$!
    for _ in $(seq 1 100); do [ -s "$work/busy/run.json" ] && break; sleep 0.1; done
    "$ratchet" run "$scenes/impact.toml" -o "$work/busy" >/dev/null 2>"$work/err.txt"
    rc=$?
    kill -TERM $first; wait $first
    [ $rc -eq 2 ] && grep -q 'another ratchet run is writing this directory' "$work/err.txt" ||
      fail "second run into a busy directory: exit $rc, $(cat "$work/err.txt")"
    "$ratchet" run "$scenes/impact.toml" -o "$work/busy" >/dev/null 2>&1 || fail "run after the first ended exited $?"
    # An empty -o is not taken for the default directory.
    "$ratchet" run -o '' "$scenes/impact.toml" >/dev/null 2>"$work/err.txt"
    [ $? -eq 2 ] && grep -q -- '--out: an empty path' "$work/err.txt" || fail "empty -o: $(cat "$work/err.txt")"
    # An output directory that is a file: a usage error (exit 2), for every command that writes one.
    : >"$work/a_file"
    for cmd in "run $scenes/impact.toml -o" "sweep $scenes/paper_small.toml -o" "sample -o" "bench step --cache"; do
      # shellcheck disable=SC2086
      "$ratchet" $cmd "$work/a_file" >/dev/null 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] && grep -q 'a_file is a file, not a directory' "$work/err.txt" || fail "$cmd FILE: exit $rc, $(cat "$work/err.txt")"
    done
    # A command that does not exist is named as such.
    "$ratchet" frobnicate >/dev/null 2>"$work/err.txt"
    grep -q 'unknown command "frobnicate" (commands: sample, run,' "$work/err.txt" || fail "unknown command: $(cat "$work/err.txt")"
    "$ratchet" bench frobnicate >/dev/null 2>"$work/err.txt"
    grep -q 'ratchet bench: unknown command "frobnicate"' "$work/err.txt" || fail "unknown bench command: $(cat "$work/err.txt")"
    # A number out of its range says so in a few words (CLI11's own check wrote out the largest
    # double, 309 digits).
    for args in "sample --cell 0" "sample --cell -1" "sample --cell inf" "sweep --amplitudes -0.5 s.toml" \
                "figures $work --gain 0" "render $work --fps 0" "bench accuracy --hold -1 s.toml"; do
      # shellcheck disable=SC2086
      "$ratchet" $args >"$work/out.txt" 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] || fail "'ratchet $args' exited $rc, expected 2"
      grep -Eq '(must be >=? 0, got|is not a finite number)' "$work/err.txt" && [ "$(wc -c <"$work/err.txt")" -lt 100 ] ||
        fail "'ratchet $args': $(cat "$work/err.txt")"
    done
    # An output directory that cannot be created is a failed run (1), not bad usage.
    touch "$work/file"
    "$ratchet" sample -o "$work/file/sub" >/dev/null 2>&1
    [ $? -eq 1 ] || fail "unwritable output should exit 1"
    "$ratchet" run "$scenes/impact.toml" -o "$work/file/sub" >/dev/null 2>"$work/err.txt"
    [ $? -eq 1 ] || fail "run: unwritable output should exit 1"
    one_line "$work/err.txt" "run into an unwritable directory"
    exit 0 ;;
  version)
    "$ratchet" --version | grep -Eq '^ratchet [0-9]+\.[0-9]+\.[0-9]+$' || fail "no version line"
    exit 0 ;;
  bench_contacts_prints_all)
    "$ratchet" bench contacts --pairs 200 --reps 3 >"$work/out.txt" || fail "bench exited $?"
    grep -q "(a) ratchet clipper" "$work/out.txt" && grep -q "(b) world-frame" "$work/out.txt" || fail "rows missing"
    grep -q "(c) Box2D" "$work/out.txt" || fail "Box2D row missing"
    exit 0 ;;
  bench_step_prints_all)
    # A short preparation of a small scene: the rows and phases must all be there, and the
    # prepared state must be cached and reused on the second call.
    "$ratchet" bench step --scene "$scenes/lattice.toml" --prepare-steps 200 --steps 50 --cache "$work/cache" >"$work/out.txt" || fail "bench step exited $?"
    for v in "full model" frictionless undamped; do
      [ "$(grep -c "^$v " "$work/out.txt")" -eq 2 ] || fail "rows for '$v' missing"
    done
    grep -q "phases (us/step): predict neighbours contacts walls integrate wait" "$work/out.txt" || fail "phase header missing"
    # The machine's two cores, probed in every round, and the verdict on the targets.
    grep -Eq "^  compute capacity  [0-9]+\.[0-9]{2}x \([0-9.]+-[0-9.]+x\)" "$work/out.txt" || fail "capacity line missing"
    grep -Eq "^  cache-line transfer between the cores  [0-9]+ ns \([0-9]+-[0-9]+ ns\)" "$work/out.txt" || fail "transfer line missing"
    grep -Eq "^targets \(issue 3\), full model: one core >= 8 M updates/s: (met|NOT met) \([0-9.]+ M\); two threads >= 1\.7x: (met|NOT met)" "$work/out.txt" || fail "targets line missing"
    [ -s "$work/cache/prepared-200-steps.bin" ] || fail "compressed state not cached"
    "$ratchet" bench step --scene "$scenes/lattice.toml" --prepare-steps 200 --steps 50 --cache "$work/cache" >"$work/out2.txt" || fail "second bench step exited $?"
    grep -q "preparing" "$work/out2.txt" && fail "cached state not reused"
    # The key beside the state: another scene file's text, or a state another build would step
    # differently (its check hash changed here by hand), is prepared again.
    key="$work/cache/prepared-200-steps.key"
    grep -Eq "^after 20 steps 0x[0-9a-f]{16}$" "$key" || fail "no check hash in the cache key: $(cat "$key")"
    { cat "$scenes/lattice.toml"; echo "# the same scene, another file"; } >"$work/lattice_copy.toml"
    "$ratchet" bench step --scene "$work/lattice_copy.toml" --prepare-steps 200 --steps 50 --cache "$work/cache" >"$work/out3.txt" || fail "third bench step exited $?"
    grep -q "^preparing" "$work/out3.txt" || fail "a cache from another scene file was reused"
    sed -i 's/^after 20 steps 0x.*/after 20 steps 0x0123456789abcdef/' "$key"
    "$ratchet" bench step --scene "$work/lattice_copy.toml" --prepare-steps 200 --steps 50 --cache "$work/cache" >"$work/out4.txt" || fail "fourth bench step exited $?"
    grep -q "was not written by this build from this scene file" "$work/out4.txt" || fail "no word of the stale cache"
    grep -q "^preparing" "$work/out4.txt" || fail "a cache another build would step differently was reused"
    grep -q "0x0123456789abcdef" "$key" && fail "the stale key was not replaced"
    exit 0 ;;
  run_analytic_scenes)
    for s in resting_grain column impact wall_bounce incline tipping lattice; do
      t0=$(date +%s%N)
      "$ratchet" run "$scenes/$s.toml" -o "$work/$s" >"$work/$s.out" 2>"$work/$s.err" || fail "run $s exited $?: $(cat "$work/$s.err")"
      echo "$s: $((($(date +%s%N) - t0) / 1000000)) ms"
      [ -s "$work/$s/states.csv" ] && [ -s "$work/$s/run.json" ] && [ -s "$work/$s/checkpoint.bin" ] || fail "$s: missing output files"
      grep -qx 'step,t,kind,id,x,y,angle,vx,vy,omega,stress,force' "$work/$s/states.csv" || fail "$s: no states.csv header"
      grep -q '^0,0,grain,0,' "$work/$s/states.csv" || fail "$s: no row of step 0"
      [ "$(json_field "$work/$s" status)" = '"completed"' ] || fail "$s: run.json status $(json_field "$work/$s" status)"
      grep -q '^  "state_hash": "0x[0-9a-f]\{16\}",$' "$work/$s/run.json" || fail "$s: no state hash in run.json"
      grep -q 'state hash  *0x' "$work/$s.out" || fail "$s: no summary"
      [ -s "$work/$s.err" ] && fail "$s: printed on stderr: $(cat "$work/$s.err")"
      no_leftovers "$work/$s"
    done
    grep -qx 'step,t,i,j,x,y,nx,ny,area,fn,ft,xi_elastic,xi_total,sliding' "$work/impact/contacts.csv" || fail "no contacts.csv header"
    [ "$(grep -c '^[0-9]' "$work/impact/contacts.csv")" -ge 1 ] || fail "impact: no contact rows"
    # lattice: 16 grains and 4 walls every 100 of 75000 steps
    [ "$(grep -c '^[0-9]' "$work/lattice/states.csv")" -eq $((751 * 20)) ] || fail "lattice: wrong number of state rows"
    grep -q '^75000,1500,wall,top,' "$work/lattice/states.csv" || fail "lattice: no top wall row at the end"
    # MODEL.md case 6: each column carries σ L / 4 (L the box width) through 3 face contacts (L_c = 2R)
    # and 2 wall contacts (L_c = 4R), each pressed A / a = f L_c / k_n deep: the top wall ends at
    # 3.5 - 14 σ R L / 4. Within 3e-3 of that compression: the corner overlaps of diagonal
    # neighbours carry a share of order δ / a (test_analytic.cpp, case 6).
    awk -F, '$1 == 75000 && $3 == "wall" && $4 == "top" {y = $6} $1 == 75000 && $3 == "wall" && $4 == "right" {x = $5}
      END {r = 1 / sqrt(atan2(0, -1)); want = 14e-3 * r * (x + 0.5) / 4; got = 3.5 - y
           if (!(got > 0) || (got - want) / want > 3e-3 || (want - got) / want > 3e-3) {print "compression " got ", analytic " want; exit 1}}' \
      "$work/lattice/states.csv" || fail "lattice: the top wall is not where the analytic compression puts it"
    # MODEL.md cases 1, 4 and 5 from what the scenes write, as a user would read them off:
    # resting_grain: the floor contact's area m g L_c / k_n (L_c = 4R) within 1e-9, its centroid
    # straight below the grain's (1e-12); incline: |xi_elastic| = m g sin 0.3 / k_t within 1e-6;
    # tipping (tan β = 1.1 b/h): the block has fallen past its side, |angle| > π/2.
    awk -F, '$1 == 10000 && $4 == "bottom" {a = $9; cx = $5} END {r = 1 / sqrt(atan2(0, -1)); want = 1e-3 * 4 * r
      if ((a - want) / want > 1e-9 || (want - a) / want > 1e-9 || cx > 1e-12 || cx < -1e-12) {print a, want, cx; exit 1}}' \
      "$work/resting_grain/contacts.csv" || fail "resting_grain: the overlap is not m g L_c / k_n below the centroid"
    awk -F, '$1 == 75000 && $4 == "bottom" {xi = $12} END {want = 1e-3 * sin(0.3) / 0.33; got = xi < 0 ? -xi : xi
      if ((got - want) / want > 1e-6 || (want - got) / want > 1e-6) {print got, want; exit 1}}' \
      "$work/incline/contacts.csv" || fail "incline: xi_elastic is not m g sin(beta) / k_t"
    awk -F, '$1 == 200000 && $3 == "grain" {a = $7} END {if (!(a < -1.5708 || a > 1.5708)) {print a; exit 1}}' \
      "$work/tipping/states.csv" || fail "tipping: the block did not tip over"
    # A run without a [protocol]: figures, inspect and serve refuse it with one line each (exit 2),
    # saying what serves it instead, and figures makes no DIR/figures first; render draws it with one
    # view for the sequence, and says so when the run wrote no contacts.csv (lattice).
    for cmd in "figures $work/lattice:no \[protocol\]: no figures" "inspect $work/lattice --top 1:tracks no contacts" \
      "serve $work/lattice --port 0:no cycle ends to replay; .ratchet serve SCENE. runs"; do
      "$ratchet" ${cmd%%:*} >/dev/null 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] && [ "$(wc -l <"$work/err.txt")" -eq 1 ] && grep -q "${cmd#*:}" "$work/err.txt" ||
        fail "${cmd%%:*}: exit $rc, $(cat "$work/err.txt")"
    done
    [ -e "$work/lattice/figures" ] && fail "figures made lattice/figures before refusing"
    "$ratchet" render "$work/lattice" --every 200 -o "$work/lattice_frames" >/dev/null 2>"$work/err.txt" || fail "render lattice exited $?"
    grep -q 'has no contacts.csv .*the frames show no contacts' "$work/err.txt" || fail "render lattice: no warning: $(cat "$work/err.txt")"
    "$ratchet" render "$work/impact" --every 100 -o "$work/impact_frames" >/dev/null 2>"$work/err.txt" || fail "render impact exited $?"
    [ -s "$work/err.txt" ] && fail "render impact warned: $(cat "$work/err.txt")"
    # The default run directory is out/<scene file stem>, relative to where ratchet runs.
    (cd "$work" && "$ratchet" run "$scenes/resting_grain.toml" >/dev/null) || fail "run without -o exited $?"
    [ -s "$work/out/resting_grain/states.csv" ] || fail "no default run directory out/resting_grain"
    exit 0 ;;
  run_bad_scene_exits_2)
    printf '[run\nsteps = 10\n' >"$work/malformed.toml"
    sed 's/^dt = 0.02$/dt = 0.02\ntimestep = 0.01/' "$scenes/impact.toml" >"$work/unknown_key.toml"
    grep -q timestep "$work/unknown_key.toml" || fail "could not write the unknown-key scene"
    for f in malformed unknown_key missing; do
      "$ratchet" run "$work/$f.toml" -o "$work/out_$f" >"$work/out.txt" 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] || fail "$f.toml exited $rc, expected 2"
      one_line "$work/err.txt" "$f.toml"
      [ $f = missing ] || grep -Eq "$f\.toml:[0-9]+:[0-9]+: " "$work/err.txt" || fail "$f.toml: no file:line:column in $(cat "$work/err.txt")"
      [ -e "$work/out_$f" ] && fail "$f.toml: a run directory was created"
    done
    exit 0 ;;
  run_resume_identical)
    "$ratchet" run "$scenes/impact.toml" -o "$work/A" --checkpoint-every 2500 >/dev/null || fail "run A exited $?"
    # B stops after step 6000 as if killed there: checkpoint.bin at step 5000, rows past it, a torn last line.
    "$ratchet" run "$scenes/impact.toml" -o "$work/B" --checkpoint-every 2500 --stop-after 6000 >/dev/null || fail "run B exited $?"
    [ "$(json_field "$work/B" status)" = '"running"' ] || fail "B: run.json status $(json_field "$work/B" status)"
    [ "$(json_field "$work/B" checkpoint_step)" = 5000 ] || fail "B: checkpoint not at step 5000"
    tail -1 "$work/B/states.csv" | grep -q '^5000,' || fail "B: states.csv does not end at the checkpoint"
    printf '6010,120.2,grain,0,-1.2' >>"$work/B/states.csv.partial"
    "$ratchet" run --resume "$scenes/impact.toml" -o "$work/B" >"$work/out.txt" 2>"$work/err.txt" || fail "resume exited $?: $(cat "$work/err.txt")"
    grep -q 'resumed at step 5000' "$work/out.txt" || fail "resume did not start at step 5000"
    same_run "$work/A" "$work/B"
    no_leftovers "$work/B"
    # Resuming a completed run does nothing.
    "$ratchet" run --resume "$scenes/impact.toml" -o "$work/B" >"$work/out.txt" || fail "second resume exited $?"
    grep -q 'already complete' "$work/out.txt" || fail "second resume did not say the run is complete"
    same_run "$work/A" "$work/B"
    # C stops during the collision (contacts from step 510 on), its checkpoint at step 550.
    "$ratchet" run "$scenes/impact.toml" -o "$work/C" --checkpoint-every 25 --stop-after 560 >/dev/null || fail "run C exited $?"
    "$ratchet" run --resume "$scenes/impact.toml" -o "$work/C" >/dev/null || fail "resume C exited $?"
    same_run "$work/A" "$work/C"
    # D is killed for real, at some moment after its first checkpoint (or after its end).
    "$ratchet" run "$scenes/tipping.toml" -o "$work/T" >/dev/null || fail "run T exited $?"
    "$ratchet" run "$scenes/tipping.toml" -o "$work/D" --checkpoint-every 1000 >/dev/null &
    pid=$!
    while [ ! -e "$work/D/checkpoint.bin" ] && kill -0 $pid 2>/dev/null; do sleep 0.01; done
    sleep 0.05
    kill -9 $pid 2>/dev/null
    wait $pid 2>/dev/null
    "$ratchet" run --resume "$scenes/tipping.toml" -o "$work/D" >/dev/null || fail "resume D exited $?"
    same_run "$work/T" "$work/D"
    no_leftovers "$work/D"
    # A corrupt checkpoint, another scene, nothing to resume: one line, exit 2.
    "$ratchet" run "$scenes/impact.toml" -o "$work/E" --checkpoint-every 2500 --stop-after 6000 >/dev/null || fail "run E exited $?"
    head -c 300 "$work/E/checkpoint.bin" >"$work/cut.bin" && mv "$work/cut.bin" "$work/E/checkpoint.bin"
    for args in "$scenes/impact.toml -o $work/E" "$scenes/column.toml -o $work/B" "$scenes/impact.toml -o $work/none" \
      "$work/nosuchdir"; do
      # shellcheck disable=SC2086
      "$ratchet" run --resume $args >"$work/out.txt" 2>"$work/err.txt"
      rc=$?
      [ $rc -eq 2 ] || fail "'run --resume $args' exited $rc, expected 2"
      one_line "$work/err.txt" "'run --resume $args'"
      case $args in
        *E) grep -q 'checkpoint.bin: checkpoint is truncated' "$work/err.txt" || fail "E: $(cat "$work/err.txt")" ;;
        *nosuchdir) grep -q 'no such run directory (nor scene file) to resume' "$work/err.txt" || fail "nosuchdir: $(cat "$work/err.txt")" ;;
      esac
    done
    [ -e "$work/none" ] && fail "resume created a run directory"
    exit 0 ;;
  run_numerical_failure_exits_1)
    # impact with 25 times its time step and 50 times its velocity: the grains overlap by 28 % at step 1.
    sed -e 's/^dt = .*/dt = 0.5/' -e 's/^velocity = \[0.01, 0.0\]/velocity = [0.5, 0.0]/' \
        -e 's/^velocity = \[-0.01, 0.0\]/velocity = [-0.5, 0.0]/' -e 's/^duration = .*/steps = 100/' \
        "$scenes/impact.toml" >"$work/big_dt.toml"
    "$ratchet" run "$work/big_dt.toml" -o "$work/f" >"$work/out.txt" 2>"$work/err.txt"
    rc=$?
    [ $rc -eq 1 ] || fail "exited $rc, expected 1"
    # Before the first step, a warning that dt is 2.7x the recommended 0.186; then the failure, one line.
    head -1 "$work/err.txt" | grep -q '^ratchet run: warning: dt = 0.5 is 2.69x the recommended dt <= 0.186 (set by the stiffest contact, of grain 0)' ||
      fail "no time-step warning first: $(cat "$work/err.txt")"
    sed 1d "$work/err.txt" >"$work/err1.txt"
    one_line "$work/err1.txt" "the failed run, after the warning,"
    grep -q "^ratchet: $work/big_dt.toml: step 1 .*time step too large for the stiffest contact, of grain 0: dt <= 0.186 recommended" "$work/err1.txt" || fail "message names no step or time step: $(cat "$work/err.txt")"
    [ -s "$work/f/checkpoint-last-good.bin" ] || fail "no checkpoint-last-good.bin"
    # The same state as tables: the two grains at step 0 (the last check passed, before step 1 failed),
    # the step the summary names, and their contact.
    grep -q 'wrote .*checkpoint-last-good.bin (state of step 0; as tables: last-good-states.csv, last-good-contacts.csv)' "$work/out.txt" ||
      fail "summary: $(cat "$work/out.txt")"
    [ "$(grep -c '^0,0,grain,' "$work/f/last-good-states.csv")" -eq 2 ] || fail "last-good-states.csv: $(cat "$work/f/last-good-states.csv")"
    head -1 "$work/f/last-good-states.csv" | grep -q 'the last state that passed a health check (step 0), before the numerical failure at step 1' ||
      fail "last-good-states.csv header: $(head -1 "$work/f/last-good-states.csv")"
    grep -qx 'step,t,i,j,x,y,nx,ny,area,fn,ft,xi_elastic,xi_total,sliding' "$work/f/last-good-contacts.csv" || fail "no last-good-contacts.csv"
    json_field "$work/f" status | grep -q '^"failed: step 1 ' || fail "run.json status $(json_field "$work/f" status)"
    # A time step so large that the positions overflow before the first health check: the neighbour
    # list built from them (it used to cast them to cell indices and abort) leaves the check to say so.
    # (resting_grain with a damping rate of 1e308: its velocities overflow at step 1.)
    sed -e 's/^viscosity = .*/viscosity = { nu = 1e308 }/' -e 's/^duration = .*/steps = 100/' \
      "$scenes/resting_grain.toml" >"$work/huge_nu.toml"
    "$ratchet" run "$work/huge_nu.toml" -o "$work/h" >/dev/null 2>"$work/err.txt"
    rc=$?
    [ $rc -eq 1 ] && grep -q '^ratchet: .*: step [0-9]* .*grain 0 has a non-finite position or velocity' "$work/err.txt" ||
      fail "nu = 1e308: exit $rc, $(cat "$work/err.txt")"
    exit 0 ;;
  run_threads_identical)
    for s in lattice column; do
      for n in 1 2; do
        "$ratchet" run "$scenes/$s.toml" -o "$work/$s-$n" --threads $n >/dev/null || fail "$s --threads $n exited $?"
      done
      [ "$(json_field "$work/$s-2" threads)" = 2 ] || fail "$s: run.json does not say 2 threads"
      same_run "$work/$s-1" "$work/$s-2"
    done
    exit 0 ;;
  run_threads_beyond_cpus_warns)
    # Pinned to one CPU, two threads: one warning line on stderr, and the results of one thread.
    command -v taskset >/dev/null || fail "taskset (util-linux) not found"
    # A shorter lattice (20 000 steps): off a terminal a run logs a progress line every 10 s, and two
    # threads on one CPU of a busy machine could take that long.
    sed 's/^duration = .*/duration = 400.0/' "$scenes/lattice.toml" >"$work/lattice.toml"
    taskset -c 0 "$ratchet" run "$work/lattice.toml" -o "$work/one" --threads 1 >/dev/null 2>"$work/err1.txt" ||
      fail "--threads 1 exited $?"
    [ ! -s "$work/err1.txt" ] || fail "--threads 1 on one CPU printed: $(cat "$work/err1.txt")"
    taskset -c 0 "$ratchet" run "$work/lattice.toml" -o "$work/two" --threads 2 >/dev/null 2>"$work/err2.txt" ||
      fail "--threads 2 exited $?"
    one_line "$work/err2.txt" "run --threads 2 on one CPU"
    grep -q "^ratchet: warning: --threads 2 is more than the 1 CPU this process may run on" "$work/err2.txt" ||
      fail "no warning: $(cat "$work/err2.txt")"
    same_run "$work/one" "$work/two"
    exit 0 ;;
  run_simd_identical)
    # The AVX-512 overlap path against the scalar one, a whole run: 64 Voronoi grains settling
    # under gravity into a box for 6000 steps, contacts forming and sliding all the way.
    cat >"$work/settle.toml" <<'TOML'
name = "simd check"
[grains.voronoi]
nx = 8
ny = 8
seed = 3
spread = 0.5
rotation = 0.5
[walls.left]
mode = "fixed"
position = -2.5
[walls.right]
mode = "fixed"
position = 10.5
[walls.bottom]
mode = "fixed"
position = -2.5
[effects]
gravity = [0.0, -1e-3]
friction = { mu = 0.25, kt = 0.33 }
viscosity = { t_r = 10.0 }
[integrator]
kind = "gear5"
dt = 0.05
[run]
duration = 300.0
[output]
states_every = 500
contacts_every = 500
TOML
    "$ratchet" run "$work/settle.toml" -o "$work/auto" >/dev/null || fail "run exited $?"
    RATCHET_SIMD=off "$ratchet" run "$work/settle.toml" -o "$work/off" >/dev/null || fail "run (RATCHET_SIMD=off) exited $?"
    [ "$(json_field "$work/off" overlap_path)" = "\"scalar\"" ] || fail "RATCHET_SIMD=off did not give the scalar path"
    echo "overlap path without RATCHET_SIMD: $(json_field "$work/auto" overlap_path)"
    [ "$(wc -l <"$work/auto/contacts.csv")" -gt 100 ] || fail "too few contacts to compare"
    same_run "$work/auto" "$work/off"
    RATCHET_SIMD=of "$ratchet" run "$work/settle.toml" -o "$work/typo" 2>"$work/typo.err" >/dev/null || fail "run (typo) exited $?"
    grep -q 'RATCHET_SIMD=of is neither' "$work/typo.err" || fail "a mistyped RATCHET_SIMD is not reported"
    exit 0 ;;
  run_again_keeps_earlier)
    # A fresh run into a directory that holds a run keeps the earlier one in backup-N (the next
    # free N), says so in one line, and leaves other files (the scene beside it) where they are.
    cp "$scenes/impact.toml" "$work/impact.toml"
    "$ratchet" run "$work/impact.toml" -o "$work" >/dev/null 2>"$work/first.err" || fail "first run exited $?"
    [ -e "$work/backup-1" ] && fail "a first run made a backup"
    cp "$work/states.csv" "$work/first-states.keep"
    for n in 1 2; do
      "$ratchet" run "$work/impact.toml" -o "$work" >/dev/null 2>"$work/again.err" || fail "run $n exited $?"
      one_line "$work/again.err" "run again"
      grep -q "held an earlier run; it is kept in $work/backup-$n" "$work/again.err" || fail "message: $(cat "$work/again.err")"
      for f in run.json states.csv contacts.csv checkpoint.bin; do
        [ -s "$work/backup-$n/$f" ] || fail "backup-$n has no $f"
        [ -s "$work/$f" ] || fail "the new run has no $f"
      done
    done
    cmp -s "$work/first-states.keep" "$work/backup-1/states.csv" || fail "backup-1 is not the first run"
    same_run "$work" "$work/backup-2"
    [ -s "$work/impact.toml" ] || fail "the scene beside the run was moved"
    grep -q '"status": "completed"' "$work/run.json" || fail "the new run did not complete"
    exit 0 ;;
  *) fail "unknown check $check" ;;
esac
